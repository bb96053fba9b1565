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
    /// Every tick: it is drawn (Rerun) or written (`--export`, `--mcap-out`).
    Whole,
    /// Until every joint's error has passed [`OPEN_LOOP_THRESHOLD_RAD`]: the report's open-loop
    /// figures are the spans, and predicting on changes none of them. The columns are not kept.
    /// (An hour's open loop leaves within seconds and is one core's 3.6 M RK4 steps.)
    SpansOnly,
}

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
    /// One prediction from the first measured state, every tick (`None` when the options asked
    /// for [`OpenLoopExtent::SpansOnly`]).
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
            OpenLoopExtent::SpansOnly => {
                let mut watch = SpanWatch::new(OPEN_LOOP_THRESHOLD_RAD);
                let measured = view(&data.measured_q_rad);
                replay::open_loop_until(&plant, &input, &replay_options(None), |predicted| {
                    watch.every_joint_passed(measured, predicted)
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
        open_loop_q_rad: (options.open_loop == OpenLoopExtent::Whole).then_some(open.q_rad),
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
    /// The whole open loop, for the outputs that draw or write it (analysed with
    /// [`OpenLoopExtent::Whole`]).
    pub fn open_loop_whole(&self) -> Result<&[Vec<f64>; JOINT_COUNT]> {
        self.open_loop_q_rad.as_ref().context(
            "internal error: the open loop was predicted for the report's spans only \
             (OpenLoopExtent::SpansOnly), not for every tick",
        )
    }
}

fn view(q: &[Vec<f64>; JOINT_COUNT]) -> [&[f64]; JOINT_COUNT] {
    [&q[0], &q[1], &q[2]]
}
