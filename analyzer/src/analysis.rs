//! From a recording to measured and predicted angles and their errors.

use anyhow::{Context, Result};
use dynamics::{Plant, SpatialLeg};

use crate::diagnosis::{self, JointDiagnosis};
use crate::metrics::{self, Metrics, OPEN_LOOP_THRESHOLD_RAD, OpenLoopSpan, SpanWatch};
use crate::replay::{self, ReplayOptions};
use crate::replay_data::ReplayData;
use minibot_log::JOINT_COUNT;
use minibot_log::ModelParams;

/// How to analyse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// k-step-ahead horizon, s.
    pub horizon_secs: f64,
    /// Measurements used to fit the velocity at each restart, s.
    pub state_fit_secs: f64,
    /// How much of the open-loop prediction to compute.
    pub open_loop: OpenLoopExtent,
}

/// How much of the open-loop prediction the outputs need.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenLoopExtent {
    /// Every tick: it is written (`--export`, `--mcap-out`), one row per tick.
    Whole,
    /// What the viewer draws: until every joint's error has passed [`OPEN_LOOP_THRESHOLD_RAD`],
    /// then at least [`OPEN_LOOP_DRAWN_PAST_SPANS_SECS`] more (on to the end of a block of
    /// [`replay::OPEN_LOOP_BLOCK_TICKS`]; the whole recording when some joint never passes).
    /// Past that the prediction has spun off the measurement for good (an hour's open loop
    /// turned 1400 times): its angles would only set the plot's scale, and predicting them was
    /// a third of `--save`'s time on an hour.
    Drawn,
    /// Until every joint's error has passed [`OPEN_LOOP_THRESHOLD_RAD`]: the report's open-loop
    /// figures are the spans, and predicting on changes none of them. The columns are not kept.
    /// (An hour's open loop leaves within seconds and is one core's 3.6 M RK4 steps.)
    SpansOnly,
}

/// How long the drawn open loop ([`OpenLoopExtent::Drawn`]) goes on after every joint's error
/// has passed the threshold, s: the divergence itself stays in view, ten seconds of it.
pub const OPEN_LOOP_DRAWN_PAST_SPANS_SECS: f64 = 10.0;

/// Measured and predicted joint angles at the measured sample times, and their errors.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub joint_names: [String; JOINT_COUNT],
    /// Log time of each tick (CLOCK_MONOTONIC), ns.
    pub log_time_nanos: Vec<i64>,
    /// Joint 1's sample time from the first tick, s (the time axis of the tables).
    pub time_secs: Vec<f64>,
    /// As logged (f32, exact).
    pub duty: [Vec<f32>; JOINT_COUNT],
    /// From the counts with the file's calibration, rad.
    pub measured_q_rad: [Vec<f64>; JOINT_COUNT],
    /// One prediction from the first measured state, from the first tick on: every tick for
    /// [`OpenLoopExtent::Whole`], the ticks drawn for [`OpenLoopExtent::Drawn`], `None` for
    /// [`OpenLoopExtent::SpansOnly`].
    pub open_loop_q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    /// Predictions restarted from the measured state every horizon.
    pub horizon_q_rad: [Vec<f64>; JOINT_COUNT],
    pub horizon_window_starts: Vec<usize>,
    /// Per joint: how long the open-loop prediction stays within
    /// [`OPEN_LOOP_THRESHOLD_RAD`], and its RMSE and largest error over that span.
    pub open_loop_span: [OpenLoopSpan; JOINT_COUNT],
    pub horizon: Metrics,
    /// Per joint: what the k-step residual follows (`diagnosis.rs`).
    pub diagnosis: [JointDiagnosis; JOINT_COUNT],
    pub options: AnalysisOptions,
    pub model: SpatialLeg,
}

/// Simulates the recording's commands with `params` and compares; `data` and `log_time_nanos`
/// (from [`ReplayData::take_from`]) become the analysis's columns, not copied.
pub fn analyse(
    data: ReplayData,
    log_time_nanos: Vec<i64>,
    params: &ModelParams,
    options: AnalysisOptions,
) -> Result<Analysis> {
    let model = SpatialLeg::new(params.leg);
    let plant = Plant::with_actuators(model, params.actuators);
    let max_step_secs = data.max_step_secs();
    let (open, horizon) = {
        let input = data.input();
        let replay_options = |horizon_secs| ReplayOptions {
            delay_secs: params.delay_s,
            horizon_secs,
            state_fit_secs: options.state_fit_secs,
            max_step_secs,
        };
        let open_loop = || match options.open_loop {
            OpenLoopExtent::Whole => replay::replay(&plant, &input, &replay_options(None)),
            OpenLoopExtent::SpansOnly | OpenLoopExtent::Drawn => {
                let past_secs = match options.open_loop {
                    OpenLoopExtent::Drawn => OPEN_LOOP_DRAWN_PAST_SPANS_SECS,
                    _ => 0.0,
                };
                let mut watch = SpanWatch::new(OPEN_LOOP_THRESHOLD_RAD);
                let measured = view(&data.measured_q_rad);
                let t = &data.hold_times_secs;
                // The time of the last tick predicted when every joint had passed.
                let mut passed_at_secs = None;
                replay::open_loop_until(&plant, &input, &replay_options(None), |predicted| {
                    let last_secs = t[predicted[0].len() - 1];
                    if passed_at_secs.is_none() && watch.every_joint_passed(measured, predicted) {
                        passed_at_secs = Some(last_secs);
                    }
                    passed_at_secs.is_some_and(|at| last_secs - at >= past_secs)
                })
            }
        };
        let k_step = || replay::replay(&plant, &input, &replay_options(Some(options.horizon_secs)));
        // Each timed on its own: they run side by side, so their times overlap (`-v` shows them).
        fn timed<T>(run: impl FnOnce() -> T) -> (T, f64) {
            let start = std::time::Instant::now();
            let result = run();
            (result, start.elapsed().as_secs_f64())
        }
        let ((open, open_secs), (horizon, horizon_secs)) =
            rayon::join(|| timed(open_loop), || timed(k_step));
        log::info!(
            "detail_secs open_loop={open_secs:.3} ({} of {} ticks)",
            open.q_rad[0].len(),
            data.hold_times_secs.len()
        );
        log::info!("detail_secs k_step={horizon_secs:.3}");
        (open, horizon)
    };
    let metrics_start = std::time::Instant::now();
    let ReplayData {
        hold_times_secs,
        sample_times_secs,
        duty,
        measured_q_rad,
        joint_names,
        count_rad,
        ..
    } = data;
    // The sample times were for the alignment only: freed before the metrics (~86 MB an hour).
    drop(sample_times_secs);
    // The k-step errors (with the open loop's spans, which stop at their first exceedance)
    // beside the diagnosis; each sums in tick order: the same figures however the cores share
    // them.
    let measured = view(&measured_q_rad);
    let ((horizon_metrics, open_loop_span), diagnosis) = rayon::join(
        || {
            let spans = metrics::open_loop_spans(
                &hold_times_secs,
                measured,
                view(&open.q_rad),
                OPEN_LOOP_THRESHOLD_RAD,
            );
            (
                metrics::compute(&model, measured, view(&horizon.q_rad)),
                spans,
            )
        },
        || {
            diagnosis::diagnose(
                &hold_times_secs,
                [&duty[0], &duty[1], &duty[2]],
                measured,
                view(&horizon.q_rad),
                &horizon.window_starts,
                count_rad,
            )
        },
    );
    log::info!(
        "detail_secs metrics={:.3}",
        metrics_start.elapsed().as_secs_f64()
    );
    Ok(Analysis {
        joint_names,
        log_time_nanos,
        time_secs: hold_times_secs,
        duty,
        measured_q_rad,
        open_loop_q_rad: (options.open_loop != OpenLoopExtent::SpansOnly).then_some(open.q_rad),
        horizon_q_rad: horizon.q_rad,
        horizon_window_starts: horizon.window_starts,
        open_loop_span,
        horizon: horizon_metrics,
        diagnosis,
        options,
        model,
    })
}

impl Analysis {
    /// The whole open loop, for the outputs that write every tick (analysed with
    /// [`OpenLoopExtent::Whole`]).
    pub fn open_loop_whole(&self) -> Result<&[Vec<f64>; JOINT_COUNT]> {
        let open_loop = self.open_loop_drawn()?;
        anyhow::ensure!(
            open_loop[0].len() == self.time_secs.len(),
            "internal error: the open loop was predicted for {} of {} ticks \
             (OpenLoopExtent::Drawn), not for every tick",
            open_loop[0].len(),
            self.time_secs.len()
        );
        Ok(open_loop)
    }

    /// The open loop as far as it was predicted, from the first tick (analysed with
    /// [`OpenLoopExtent::Drawn`] or [`OpenLoopExtent::Whole`]).
    pub fn open_loop_drawn(&self) -> Result<&[Vec<f64>; JOINT_COUNT]> {
        self.open_loop_q_rad.as_ref().context(
            "internal error: the open loop was predicted for the report's spans only \
             (OpenLoopExtent::SpansOnly), not kept",
        )
    }
}

fn view(q: &[Vec<f64>; JOINT_COUNT]) -> [&[f64]; JOINT_COUNT] {
    [&q[0], &q[1], &q[2]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics::nalgebra::Vector3;
    use dynamics::{Command, JointActuator, LegParams, LegState, rk4_step};

    const TICK_SECS: f64 = 0.001;

    fn params() -> ModelParams {
        ModelParams {
            leg: LegParams::si(),
            actuators: [JointActuator::default(); JOINT_COUNT],
            delay_s: 0.0,
        }
    }

    /// `secs` of 1 kHz ticks under slow sine duties, every joint read at its tick; measured is
    /// the model's own motion from rest when `follows_the_model`, else a leg that never moved.
    fn recording(secs: f64, follows_the_model: bool) -> ReplayData {
        let n = (secs / TICK_SECS).round() as usize;
        let times: Vec<f64> = (0..n).map(|k| k as f64 * TICK_SECS).collect();
        let duty: [Vec<f32>; JOINT_COUNT] = std::array::from_fn(|j| {
            let phase = j as f64;
            times
                .iter()
                .map(|&t| (0.4 * (2.0 * t + phase).sin()) as f32)
                .collect()
        });
        let mut measured: [Vec<f64>; JOINT_COUNT] = std::array::from_fn(|_| vec![0.0; n]);
        if follows_the_model {
            let p = params();
            let plant = Plant::with_actuators(SpatialLeg::new(p.leg), p.actuators);
            let mut x = LegState::new(Vector3::zeros(), Vector3::zeros()).to_vector();
            for k in 0..n {
                for j in 0..JOINT_COUNT {
                    measured[j][k] = x[j];
                }
                let d = Vector3::from_fn(|j, _| f64::from(duty[j][k]));
                let f = |_, x: &_| plant.derivative(x, &Command::Duty(d));
                x = rk4_step(f, 0.0, &x, TICK_SECS);
            }
        }
        ReplayData {
            sample_times_secs: std::array::from_fn(|_| times.clone()),
            hold_times_secs: times,
            duty,
            measured_q_rad: measured,
            loop_rate_hz: 1.0 / TICK_SECS,
            count_rad: [2.0 * std::f64::consts::PI / 6400.0; JOINT_COUNT],
            joint_names: ["hip_roll".into(), "hip_pitch".into(), "knee".into()],
        }
    }

    fn analysed(data: &ReplayData, open_loop: OpenLoopExtent) -> Analysis {
        let n = data.hold_times_secs.len() as i64;
        let options = AnalysisOptions {
            horizon_secs: 0.5,
            state_fit_secs: 0.05,
            open_loop,
        };
        let log_time_nanos = (0..n).map(|k| k * 1_000_000).collect();
        analyse(data.clone(), log_time_nanos, &params(), options).unwrap()
    }

    #[test]
    fn the_drawn_open_loop_goes_on_ten_seconds_past_the_spans_as_a_prefix_of_the_whole() {
        let data = recording(16.0, false);
        let n = data.hold_times_secs.len();
        let whole = analysed(&data, OpenLoopExtent::Whole);
        let drawn = analysed(&data, OpenLoopExtent::Drawn);
        let spans_only = analysed(&data, OpenLoopExtent::SpansOnly);
        let passed_secs = whole
            .open_loop_span
            .iter()
            .map(|s| {
                assert!(s.exceeded, "{s:?}");
                s.within_secs
            })
            .fold(0.0, f64::max);
        assert!(passed_secs < 3.0, "every joint leaves by {passed_secs} s");

        let columns = drawn.open_loop_drawn().unwrap();
        let drawn_ticks = columns[0].len();
        let end_secs = drawn.time_secs[drawn_ticks - 1];
        // On to whole blocks of predicted ticks: the first block end 10 s past the block end
        // where the last joint had passed.
        let block_secs = replay::OPEN_LOOP_BLOCK_TICKS as f64 * TICK_SECS;
        assert!(drawn_ticks < n, "{drawn_ticks} of {n} ticks drawn");
        assert!(
            end_secs >= passed_secs + OPEN_LOOP_DRAWN_PAST_SPANS_SECS - 1e-9
                && end_secs <= passed_secs + OPEN_LOOP_DRAWN_PAST_SPANS_SECS + 2.0 * block_secs,
            "drawn to {end_secs} s, the spans end by {passed_secs} s"
        );
        let all = whole.open_loop_whole().unwrap();
        for j in 0..JOINT_COUNT {
            assert_eq!(columns[j][..], all[j][..drawn_ticks], "joint {j}");
        }
        // The report is the same whichever extent was asked for.
        for other in [&drawn, &spans_only] {
            assert_eq!(other.open_loop_span, whole.open_loop_span);
            assert_eq!(other.horizon_q_rad, whole.horizon_q_rad);
        }
        // Files that write every tick are refused a drawn or report-only open loop.
        assert!(drawn.open_loop_whole().is_err());
        assert!(spans_only.open_loop_drawn().is_err());
    }

    #[test]
    fn an_open_loop_that_never_leaves_the_measurement_is_drawn_to_the_end() {
        let data = recording(12.0, true);
        let drawn = analysed(&data, OpenLoopExtent::Drawn);
        assert!(drawn.open_loop_span.iter().all(|s| !s.exceeded));
        let columns = drawn.open_loop_whole().unwrap();
        assert_eq!(columns[0].len(), data.hold_times_secs.len());
    }
}
