//! The records a recording starts with: `recorder`, `robot`, `calibration` and (sim) `sim_truth`
//! or, with `--sim-plant`, the plant's `plant_truth`, the config and URDF attachments.

use minibot_log::{META_CALIBRATION, META_PLANT_TRUTH, META_RECORDER, META_ROBOT, META_SIM_TRUTH};

use super::plan::{RunPlan, SIM_FIXED_START_MONOTONIC_NANOS};
use crate::{
    Backend, FileHeader, RunInfo, calibration_record, realtime_minus_monotonic_nanos,
    realtime_nanos, recorder_record, robot_record,
};

/// The wall clock of the run: (CLOCK_REALTIME − CLOCK_MONOTONIC, start in Unix ns). A fixed start
/// (`--sim-start-unix-nanos`) fixes the wall clock too, so the file repeats.
pub fn wall_clock(plan: &RunPlan) -> (i128, u64) {
    match plan.sim.start_unix_nanos {
        Some(unix) => (
            i128::from(unix) - i128::from(SIM_FIXED_START_MONOTONIC_NANOS),
            unix,
        ),
        None => (realtime_minus_monotonic_nanos(), realtime_nanos()),
    }
}

/// The file's header for `plan` on `backend`.
pub fn file_header(plan: &RunPlan, backend: &Backend, wall_clock: (i128, u64)) -> FileHeader {
    let config = &plan.config;
    let (offset, start_realtime_nanos) = wall_clock;
    let run = RunInfo {
        backend: backend.name.to_string(),
        command_line: plan.command_line.clone(),
        profile: plan.profile.describe(),
        loop_rate_hz: config.loop_rate_hz,
        duty_limit: plan.loop_settings.duty_limit,
        dry_run: plan.loop_settings.dry_run,
        realtime_minus_monotonic_nanos: offset,
        start_realtime_nanos,
    };
    let mut calibration = calibration_record(config, &backend.pwm_kinds);
    if plan.sim.initial_q_given {
        calibration.zero_pose = "counts are 0 at q = 0 (hanging straight down); this sim run \
             started at rest at sim_truth.initial_q_rad, counted from q = 0"
            .to_string();
    }
    let mut metadata = vec![
        (
            META_RECORDER.to_string(),
            recorder_record(config, &run).to_metadata(),
        ),
        (
            META_ROBOT.to_string(),
            robot_record(config, &config.nominal_leg()).to_metadata(),
        ),
        (META_CALIBRATION.to_string(), calibration.to_metadata()),
    ];
    if let Some(sim) = &backend.sim {
        // Our plant's truth, or the external plant's: never both (ours is not the physics then).
        let (name, truth) = match sim.plant_truth() {
            Some(plant_truth) => (META_PLANT_TRUTH, plant_truth.clone()),
            None => (META_SIM_TRUTH, sim.truth().record().to_metadata()),
        };
        metadata.push((name.to_string(), truth));
    }
    FileHeader {
        metadata,
        config_toml: Some(plan.config_text.clone()),
        urdf: Some(config.urdf(false)),
        start_log_time_nanos: backend.clock.now_nanos(),
    }
}
