//! From a recording to measured and predicted angles and their errors.

use anyhow::Result;
use dynamics::{Plant, SpatialLeg};

use crate::diagnosis::{self, JointDiagnosis};
use crate::metrics::{self, Metrics, OPEN_LOOP_THRESHOLD_RAD, OpenLoopSpan};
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
    /// One prediction from the first measured state.
    pub open_loop_q_rad: [Vec<f64>; JOINT_COUNT],
    /// Predictions restarted from the measured state every horizon.
    pub horizon_q_rad: [Vec<f64>; JOINT_COUNT],
    pub horizon_window_starts: Vec<usize>,
    pub open_loop: Metrics,
    /// Per joint: how long the open-loop prediction stays within
    /// [`OPEN_LOOP_THRESHOLD_RAD`], and its RMSE over that span.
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
        let run = |horizon_secs| {
            replay::replay(
                &plant,
                &input,
                &ReplayOptions {
                    delay_secs: params.delay_s,
                    horizon_secs,
                    state_fit_secs: options.state_fit_secs,
                    max_step_secs,
                },
            )
        };
        // Each timed on its own: they run side by side, so their times overlap (`-v` shows them).
        let timed = |horizon_secs| {
            let start = std::time::Instant::now();
            let prediction = run(horizon_secs);
            (prediction, start.elapsed().as_secs_f64())
        };
        let ((open, open_secs), (horizon, horizon_secs)) =
            rayon::join(|| timed(None), || timed(Some(options.horizon_secs)));
        log::info!("detail_secs open_loop={open_secs:.3}");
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
    // Four independent summaries, side by side (each sums in tick order: the same figures
    // however the cores share them).
    let measured = view(&measured_q_rad);
    let ((open_loop, horizon_metrics), (open_loop_span, diagnosis)) = rayon::join(
        || {
            rayon::join(
                || metrics::compute(&model, measured, view(&open.q_rad)),
                || metrics::compute(&model, measured, view(&horizon.q_rad)),
            )
        },
        || {
            rayon::join(
                || {
                    metrics::open_loop_spans(
                        &hold_times_secs,
                        measured,
                        view(&open.q_rad),
                        OPEN_LOOP_THRESHOLD_RAD,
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
        open_loop_q_rad: open.q_rad,
        horizon_q_rad: horizon.q_rad,
        horizon_window_starts: horizon.window_starts,
        open_loop,
        open_loop_span,
        horizon: horizon_metrics,
        diagnosis,
        options,
        model,
    })
}

fn view(q: &[Vec<f64>; JOINT_COUNT]) -> [&[f64]; JOINT_COUNT] {
    [&q[0], &q[1], &q[2]]
}
