//! From a recording to measured and predicted angles and their errors: the analysis's options
//! and what it finds. `engine.rs` runs it, segment by segment (`segments.rs`), as the ticks
//! come.

use anyhow::{Context, Result};
use dynamics::{Plant, SpatialLeg};

use crate::diagnosis::JointDiagnosis;
use crate::metrics::{Metrics, OpenLoopSpan};
use crate::replay::ReplayOptions;
use crate::replay_data::ReplayData;
use minibot_log::JOINT_COUNT;
use minibot_log::ModelParams;

mod engine;
mod segments;
mod viewer_rows;

pub use segments::SEGMENT_TICKS;
pub use viewer_rows::{LegRow, ThinnedRows, ViewerRows, ViewerRowsOptions};
// Built by the engine alone; the viewer's tests build rows by hand.
#[cfg(test)]
pub use viewer_rows::PlotRow;

/// How to analyse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisOptions {
    /// k-step-ahead horizon, s.
    pub horizon_secs: f64,
    /// Measurements used to fit the velocity at each restart, s; 0 for no fit
    /// ([`crate::replay::ReplayOptions::state_fit_secs`]).
    pub state_fit_secs: f64,
    /// How much of the open-loop prediction to compute.
    pub open_loop: OpenLoopExtent,
    /// Keep every tick's columns: the times, duties and measured angles, and the k-step
    /// prediction (the per-tick files write them). Else only the figures (and the viewer's
    /// rows) are kept, and the analysis holds one segment's ticks at a time, however long the
    /// recording.
    pub keep_columns: bool,
    /// Keep the rows the viewer draws (`viewer_rows.rs`: within a budget, however long the
    /// recording).
    pub viewer: Option<ViewerRowsOptions>,
}

/// How much of the open-loop prediction the outputs need.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OpenLoopExtent {
    /// Every tick: it is written (`--export`, `--mcap-out`), one row per tick.
    Whole,
    /// What the viewer draws: until every joint's error has passed [`crate::metrics::OPEN_LOOP_THRESHOLD_RAD`],
    /// then at least [`OPEN_LOOP_DRAWN_PAST_SPANS_SECS`] more (on to the end of a block of
    /// [`crate::replay::OPEN_LOOP_BLOCK_TICKS`]; the whole recording when some joint never
    /// passes).
    /// Past that the prediction has spun off the measurement for good (an hour's open loop
    /// turned 1400 times): its angles would only set the plot's scale, and predicting them was
    /// a third of `--save`'s time on an hour.
    Drawn,
    /// Until every joint's error has passed [`crate::metrics::OPEN_LOOP_THRESHOLD_RAD`]: the report's open-loop
    /// figures are the spans, and predicting on changes none of them. The columns are not kept.
    /// (An hour's open loop leaves within seconds and is one core's 3.6 M RK4 steps.)
    SpansOnly,
}

/// How long the drawn open loop ([`OpenLoopExtent::Drawn`]) goes on after every joint's error
/// has passed the threshold, s: the divergence itself stays in view, ten seconds of it.
pub const OPEN_LOOP_DRAWN_PAST_SPANS_SECS: f64 = 10.0;

/// Measured and predicted joint angles at the measured sample times, and their errors. The
/// columns are every tick's with [`AnalysisOptions::keep_columns`], else empty.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub joint_names: [String; JOINT_COUNT],
    /// The ticks analysed.
    pub ticks: usize,
    /// The last tick's time from the first's, s.
    pub duration_secs: f64,
    /// Log time of each tick (CLOCK_MONOTONIC), ns.
    pub log_time_nanos: Vec<i64>,
    /// Joint 1's sample time from the first tick, s (the time axis of the tables).
    pub time_secs: Vec<f64>,
    /// As logged (f32, exact).
    pub duty: [Vec<f32>; JOINT_COUNT],
    /// From the counts with the file's calibration, rad.
    pub measured_q_rad: [Vec<f64>; JOINT_COUNT],
    /// One prediction from the first measured state, from the first tick on, with
    /// [`AnalysisOptions::keep_columns`]: every tick for [`OpenLoopExtent::Whole`], the ticks
    /// drawn for [`OpenLoopExtent::Drawn`]; else `None` (the viewer's are in `viewer_rows`).
    pub open_loop_q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    /// Predictions restarted from the measured state every horizon, every tick; `None` unless
    /// [`AnalysisOptions::keep_columns`].
    pub horizon_q_rad: Option<[Vec<f64>; JOINT_COUNT]>,
    pub horizon_window_starts: Vec<usize>,
    /// Per joint: how long the open-loop prediction stays within
    /// [`crate::metrics::OPEN_LOOP_THRESHOLD_RAD`], and its RMSE and largest error over that span.
    pub open_loop_span: [OpenLoopSpan; JOINT_COUNT],
    pub horizon: Metrics,
    /// Per joint: what the k-step residual follows (`diagnosis.rs`).
    pub diagnosis: [JointDiagnosis; JOINT_COUNT],
    /// What the viewer draws, with [`AnalysisOptions::viewer`].
    pub viewer_rows: Option<ViewerRows>,
    pub options: AnalysisOptions,
    pub model: SpatialLeg,
}

/// An analysis fed its recording block by block as it is read: with
/// [`AnalysisOptions::keep_columns`] off, what it holds does not grow with the recording.
pub struct AnalysisRun {
    engine: engine::Engine,
    model: SpatialLeg,
    options: AnalysisOptions,
}

impl AnalysisRun {
    /// For a recording whose replay data (loop rate, counts, joint names) is that of `empty`.
    pub fn new(empty: ReplayData, params: &ModelParams, options: AnalysisOptions) -> AnalysisRun {
        Self::with_segments(empty, params, options, SEGMENT_TICKS)
    }

    /// As [`AnalysisRun::new`], with segments of at least `segment_ticks` ticks (tests cut
    /// smaller).
    fn with_segments(
        empty: ReplayData,
        params: &ModelParams,
        options: AnalysisOptions,
        segment_ticks: usize,
    ) -> AnalysisRun {
        let model = SpatialLeg::new(params.leg);
        let replay = ReplayOptions {
            delay_secs: params.delay_s,
            horizon_secs: Some(options.horizon_secs),
            state_fit_secs: options.state_fit_secs,
            max_step_secs: empty.max_step_secs(),
        };
        let plant = Plant::with_actuators(model, params.actuators);
        AnalysisRun {
            engine: engine::Engine::new(plant, empty, replay, options, segment_ticks),
            model,
            options,
        }
    }

    /// The next ticks: their replay data and log times.
    pub fn push(&mut self, block: ReplayData, log_time_nanos: Vec<i64>) {
        self.engine.push(block, log_time_nanos);
    }

    /// Analyses the rest and gives the analysis.
    pub fn finish(self) -> Analysis {
        let found = self.engine.finish();
        let keep = self.options.keep_columns;
        let ReplayData {
            hold_times_secs,
            duty,
            measured_q_rad,
            joint_names,
            ..
        } = found.data;
        let kept = |c: Vec<f64>| if keep { c } else { Vec::new() };
        Analysis {
            joint_names,
            ticks: found.ticks,
            duration_secs: found.duration_secs,
            log_time_nanos: if keep {
                found.log_time_nanos
            } else {
                Vec::new()
            },
            time_secs: kept(hold_times_secs),
            duty: duty.map(|d| if keep { d } else { Vec::new() }),
            measured_q_rad: measured_q_rad.map(kept),
            open_loop_q_rad: found.open_loop_q_rad,
            horizon_q_rad: found.k_step_q_rad,
            horizon_window_starts: found.window_starts,
            open_loop_span: found.open_loop_span,
            horizon: found.k_step,
            diagnosis: found.diagnosis,
            viewer_rows: found.viewer_rows,
            options: self.options,
            model: self.model,
        }
    }
}

impl Analysis {
    /// The k-step prediction of every tick (analysed with [`AnalysisOptions::keep_columns`]).
    pub fn horizon_columns(&self) -> Result<&[Vec<f64>; JOINT_COUNT]> {
        self.horizon_q_rad.as_ref().context(
            "internal error: the k-step prediction was summed for the report only \
             (AnalysisOptions::keep_columns off), not kept",
        )
    }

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::{self, Prediction};
    use crate::{diagnosis, metrics};
    use dynamics::nalgebra::Vector3;

    /// The analysis of the whole recording, pushed at once.
    fn analyse(data: ReplayData, params: &ModelParams, options: AnalysisOptions) -> Analysis {
        let n = data.len() as i64;
        let mut run = AnalysisRun::new(data.empty_like(), params, options);
        run.push(data, (0..n).map(|k| k * 1_000_000).collect());
        run.finish()
    }

    fn view(q: &[Vec<f64>; JOINT_COUNT]) -> [&[f64]; JOINT_COUNT] {
        [&q[0], &q[1], &q[2]]
    }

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
        let options = AnalysisOptions {
            horizon_secs: 0.5,
            state_fit_secs: 0.05,
            open_loop,
            keep_columns: true,
            viewer: None,
        };
        analyse(data.clone(), &params(), options)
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

    /// The whole reference: each figure computed over the whole recording's columns.
    fn by_columns(data: &ReplayData, params: &ModelParams) -> (Prediction, Analysis) {
        let plant = Plant::with_actuators(SpatialLeg::new(params.leg), params.actuators);
        let options = |horizon_secs| ReplayOptions {
            delay_secs: params.delay_s,
            horizon_secs,
            state_fit_secs: 0.05,
            max_step_secs: data.max_step_secs(),
        };
        let k_step = replay::replay(&plant, &data.input(), &options(Some(0.5)));
        let open = replay::replay(&plant, &data.input(), &options(None));
        let measured = view(&data.measured_q_rad);
        let mut a = analysed_with(data, params, OpenLoopExtent::Whole, usize::MAX, data.len());
        a.horizon = metrics::compute(&plant.model, measured, view(&k_step.q_rad));
        a.diagnosis = diagnosis::diagnose(
            &data.hold_times_secs,
            [&data.duty[0], &data.duty[1], &data.duty[2]],
            measured,
            view(&k_step.q_rad),
            &k_step.window_starts,
            data.count_rad,
        );
        a.open_loop_span = metrics::open_loop_spans(
            &data.hold_times_secs,
            measured,
            view(&open.q_rad),
            metrics::OPEN_LOOP_THRESHOLD_RAD,
        );
        (open, a)
    }

    /// The analysis pushed in blocks of `block_ticks`, in segments of `segment_ticks` (columns
    /// kept with the whole extent); also the most ticks it held at once.
    fn analysed_with(
        data: &ReplayData,
        params: &ModelParams,
        open_loop: OpenLoopExtent,
        segment_ticks: usize,
        block_ticks: usize,
    ) -> Analysis {
        analysed_holding(data, params, open_loop, segment_ticks, block_ticks).0
    }

    fn analysed_holding(
        data: &ReplayData,
        params: &ModelParams,
        open_loop: OpenLoopExtent,
        segment_ticks: usize,
        block_ticks: usize,
    ) -> (Analysis, usize) {
        let options = AnalysisOptions {
            horizon_secs: 0.5,
            state_fit_secs: 0.05,
            open_loop,
            keep_columns: open_loop == OpenLoopExtent::Whole,
            viewer: None,
        };
        let mut run = AnalysisRun::with_segments(data.empty_like(), params, options, segment_ticks);
        let mut held = 0;
        let n = data.len();
        for from in (0..n).step_by(block_ticks) {
            let block = data.slice(from..(from + block_ticks).min(n));
            let log_time_nanos = (from..from + block.len()).map(|k| k as i64).collect();
            run.push(block, log_time_nanos);
            held = held.max(run.engine.held_ticks());
        }
        (run.finish(), held)
    }

    #[test]
    fn the_viewers_rows_pushed_in_blocks_are_the_whole_columns_at_their_ticks() {
        // A leg that never moved: the open loop leaves it within 3 s and is drawn to ~13 s.
        let data = recording(16.0, false);
        let n = data.len();
        let options = |keep_columns, open_loop| AnalysisOptions {
            horizon_secs: 0.5,
            state_fit_secs: 0.05,
            open_loop,
            keep_columns,
            viewer: Some(ViewerRowsOptions {
                leg_ticks_per_frame: 33,
            }),
        };
        let run = |options, segment_ticks, block_ticks: usize| {
            let mut run =
                AnalysisRun::with_segments(data.empty_like(), &params(), options, segment_ticks);
            for from in (0..n).step_by(block_ticks) {
                let block = data.slice(from..(from + block_ticks).min(n));
                let log_time_nanos = (from..from + block.len()).map(|k| 7 * k as i64).collect();
                run.push(block, log_time_nanos);
            }
            run.finish()
        };
        let whole = run(options(true, OpenLoopExtent::Whole), usize::MAX, n);
        let columns = whole.horizon_q_rad.as_ref().unwrap();
        let open_loop = whole.open_loop_q_rad.as_ref().unwrap();
        let drawn = run(options(false, OpenLoopExtent::Drawn), 2000, 333);
        let rows = drawn.viewer_rows.as_ref().unwrap();
        assert!(drawn.horizon_q_rad.is_none() && drawn.open_loop_q_rad.is_none());
        // Every tick plotted (16 000 are within the budget), each its own columns' values.
        assert_eq!(rows.plots.keys(), (0..n as u64).collect::<Vec<_>>());
        for (&k, r) in rows.plots.keys().iter().zip(&rows.plots.rows) {
            let k = k as usize;
            let at = |c: &[Vec<f64>; JOINT_COUNT]| std::array::from_fn(|j| c[j][k]);
            assert_eq!(r.measured_q_rad, at(&data.measured_q_rad));
            assert_eq!(r.predicted_q_rad, at(columns), "tick {k}");
            assert_eq!(r.duty, std::array::from_fn(|j| data.duty[j][k]));
        }
        assert_eq!(rows.plots.log_time_nanos[n - 1], 7 * (n as i64 - 1));
        // The leg every 33rd tick.
        assert_eq!(rows.leg.len(), n.div_ceil(33));
        for (&t, r) in rows.leg.log_time_nanos.iter().zip(&rows.leg.rows) {
            let k = (t / 7) as usize;
            assert_eq!(k % 33, 0);
            assert_eq!(r.measured_q_rad[1], data.measured_q_rad[1][k]);
            assert_eq!(r.predicted_q_rad[2], columns[2][k]);
        }
        // The open loop as far as it is drawn, the whole one's prefix.
        let drawn_rows = &rows.open_loop;
        assert!(drawn_rows.ticks < n && drawn_rows.ticks == drawn_rows.rows.len());
        for (k, q) in drawn_rows.rows.rows.iter().enumerate() {
            assert_eq!(*q, std::array::from_fn(|j| open_loop[j][k]));
        }
        assert_eq!(
            drawn_rows.last_secs,
            Some(data.hold_times_secs[drawn_rows.ticks - 1])
        );
        // The rows are those of the whole recording analysed at once.
        let whole_rows = whole.viewer_rows.as_ref().unwrap();
        assert_eq!(whole_rows.plots.rows, rows.plots.rows);
        assert_eq!(whole_rows.leg.rows, rows.leg.rows);
    }

    #[test]
    fn the_analysis_pushed_in_blocks_is_the_analysis_of_the_whole() {
        let mut data = recording(6.0, true);
        // A measurement the model does not follow exactly, quantised as an encoder reads it.
        for (j, q) in data.measured_q_rad.iter_mut().enumerate() {
            for (k, x) in q.iter_mut().enumerate() {
                let wobble = 2e-3 * ((k as f64) * 0.013 + j as f64).sin();
                *x = ((*x + wobble) / 1e-3).round() * 1e-3;
            }
        }
        let n = data.len();
        // 30 ms of delay reaches back past the segments' margin of ticks.
        for delay_s in [0.0, 0.03] {
            let params = ModelParams {
                delay_s,
                ..params()
            };
            let (open, whole) = by_columns(&data, &params);
            assert!(
                whole.open_loop_span.iter().all(|s| s.exceeded),
                "delay {delay_s}"
            );
            // Segments of two windows (1000 ticks: the diagnosis's shift is the same), pushed
            // whole, in blocks of 333 ticks and tick by tick; and one segment.
            for (segment_ticks, block_ticks) in [(700, n), (700, 333), (700, 1), (usize::MAX, n)] {
                let case =
                    format!("delay {delay_s}, segments {segment_ticks}, blocks {block_ticks}");
                let kept = analysed_with(
                    &data,
                    &params,
                    OpenLoopExtent::Whole,
                    segment_ticks,
                    block_ticks,
                );
                assert_eq!(kept.horizon_q_rad, whole.horizon_q_rad, "{case}");
                assert_eq!(kept.open_loop_q_rad.as_ref(), Some(&open.q_rad), "{case}");
                assert_eq!(kept.measured_q_rad, data.measured_q_rad, "{case}");
                let (summed, held) = analysed_holding(
                    &data,
                    &params,
                    OpenLoopExtent::SpansOnly,
                    segment_ticks,
                    block_ticks,
                );
                assert!(summed.horizon_q_rad.is_none() && summed.time_secs.is_empty());
                for a in [&kept, &summed] {
                    assert_eq!(a.ticks, n);
                    assert_eq!(a.duration_secs, data.hold_times_secs[n - 1]);
                    assert_eq!(a.horizon_window_starts, whole.horizon_window_starts);
                    // The sums go in tick order: the same to the bit, but for the link ends,
                    // summed in four parts of each segment.
                    assert_eq!(a.diagnosis, whole.diagnosis, "{case}");
                    assert_eq!(a.open_loop_span, whole.open_loop_span, "{case}");
                    assert_eq!(a.horizon.joint_rad, whole.horizon.joint_rad, "{case}");
                    for (x, y) in a.horizon.link_end_m.iter().zip(&whole.horizon.link_end_m) {
                        assert_eq!((x.max, x.samples), (y.max, y.samples), "{case}");
                        assert!(
                            (x.rmse - y.rmse).abs() <= 1e-14 * y.rmse,
                            "{case}: {x:?} {y:?}"
                        );
                    }
                }
                // Cut into segments, it held two segments' ticks at most, not the recording's.
                if segment_ticks == 700 && block_ticks < n {
                    assert!(
                        held <= 1000 + 500 + block_ticks,
                        "{case}: held {held} of {n}"
                    );
                }
            }
            assert!(
                whole
                    .diagnosis
                    .iter()
                    .any(|d| d.correlations.velocity != 0.0),
                "{:?}",
                whole.diagnosis
            );
        }
    }
}
