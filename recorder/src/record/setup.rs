//! What a plan gives the backend and the writer, built in one place for `record` and for the
//! benchmarks and tests that drive `run_loop` themselves (so they run what a recording runs).

use std::fs::File;
use std::time::Duration;

use super::plan::{RunPlan, SimPlan};
use crate::{SimSetup, WriterOptions};

impl SimPlan {
    /// The sim backend's set-up; `pin_log` is the opened `--sim-pin-log` file, if any.
    pub fn setup(&self, pin_log: Option<File>) -> SimSetup {
        SimSetup {
            options: self.options,
            virtual_clock: self.virtual_clock,
            virtual_clock_start_nanos: self.virtual_clock_start_nanos,
            pin_log,
            stall_after_nanos: self.stall_after_nanos,
            plant_command: self.plant_command.clone(),
        }
    }
}

impl RunPlan {
    /// The writer's options the plan decides (flush interval, queue, `/tf` rate and frames,
    /// virtual-clock behaviour, parts); the caller adds its live tap and heartbeat.
    pub fn writer_options(&self) -> WriterOptions {
        let leg = self.config.nominal_leg();
        WriterOptions {
            flush_interval: Duration::from_secs_f64(self.config.flush_interval_secs),
            queue_capacity: self.output.queue_capacity,
            tf_every_n_ticks: self.output.tf_every_n_ticks,
            transforms: Some(Box::new(move |t, q| {
                minibot_log::leg_transforms(&leg, t, q)
            })),
            backpressure: self.sim.virtual_clock,
            // On the virtual clock the chunks close at virtual times: the file's layout is then
            // the one a real-time run of the same length has, and it repeats.
            flush_on_log_time: self.sim.virtual_clock,
            split_interval: self.output.split_interval,
            compression_level: self.config.zstd_level,
            ..WriterOptions::default()
        }
    }
}
