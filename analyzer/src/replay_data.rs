//! A recording in the form the replay takes, built once for `analyzer RUN.mcap` and for
//! `analyzer fit`: times in seconds from the first sample, duty per tick, measured angles from the
//! counts with the file's calibration (the angle each count stands for at its sample time:
//! `minibot_log::sampled_angles_rad`), and the longest integration step (the recorder's sim leg
//! sub-steps a hold longer than four loop periods, a stall; so does the replay).

use anyhow::{Context, Result};
use minibot_log::{
    CalibrationRecord, JOINT_COUNT, META_CALIBRATION, META_RECORDER, RecorderRecord, Recording,
    sampled_angles_rad,
};

use rayon::prelude::*;

use crate::replay::ReplayInput;

/// Hold intervals longer than this many loop periods are cut into equal RK4 steps.
const MAX_STEP_PERIODS: f64 = 4.0;

/// What the replay of one recording works from.
#[derive(Debug, Clone)]
pub struct ReplayData {
    /// Start of each hold (tick k's log time: its encoder read, where its duty begins), s from
    /// the first tick's (every time here is from there).
    pub hold_times_secs: Vec<f64>,
    /// When each joint's angle was sampled, s.
    pub sample_times_secs: [Vec<f64>; JOINT_COUNT],
    /// Duty of each tick, per joint, as the file holds it (exact: a multiple of 2⁻¹⁶).
    pub duty: [Vec<f32>; JOINT_COUNT],
    /// From the counts with the file's calibration, rad.
    pub measured_q_rad: [Vec<f64>; JOINT_COUNT],
    /// The loop rate the recorder ran at (`recorder.loop_rate_hz`), Hz.
    pub loop_rate_hz: f64,
    /// One encoder count of each joint (1 / the calibration's `counts_per_rad`), rad.
    pub count_rad: [f64; JOINT_COUNT],
    /// The joints' names, from the calibration record.
    pub joint_names: [String; JOINT_COUNT],
}

impl ReplayData {
    /// Reads what the replay needs from a recording that passed `require_joints`.
    pub fn from_recording(rec: &Recording) -> Result<ReplayData> {
        let (recorder, calibration) = records(rec)?;
        let ticks = &rec.ticks;
        // Holds start at each tick's log time; each joint's angle is compared at its own sample
        // time (the kernel time of its last edge, or the read when no edge came).
        let t0 = ticks.log_time_nanos[0];
        Ok(ReplayData {
            hold_times_secs: secs(&ticks.log_time_nanos, t0),
            sample_times_secs: std::array::from_fn(|j| secs(&ticks.sample_time_nanos[j], t0)),
            duty: ticks.duty.clone(),
            measured_q_rad: std::array::from_fn(|j| {
                sampled_angles_rad(
                    &ticks.counts[j],
                    |k| ticks.sample_time_nanos[j][k] != ticks.log_time_nanos[k],
                    calibration.joints[j].counts_per_rad,
                )
            }),
            loop_rate_hz: recorder.loop_rate_hz,
            count_rad: calibration
                .joints
                .each_ref()
                .map(|c| 1.0 / c.counts_per_rad),
            joint_names: calibration.joints.map(|c| c.name),
        })
    }

    /// As [`ReplayData::from_recording`], taking the tick columns out of `rec`: each is dropped
    /// once converted, so the ticks and the replay data are never held whole side by side (an
    /// hour at 1 kHz: ~270 MB less at the peak). The joints are converted side by side (two
    /// cores: 0.12 → 0.08 s on the hour, the same peak). Returns the log times beside it;
    /// `rec.ticks` is left empty.
    pub fn take_from(rec: &mut Recording) -> Result<(ReplayData, Vec<i64>)> {
        let (recorder, calibration) = records(rec)?;
        let mut ticks = std::mem::take(&mut rec.ticks);
        let t0 = ticks.log_time_nanos[0];
        let counts = std::mem::take(&mut ticks.counts);
        let sample_nanos = std::mem::take(&mut ticks.sample_time_nanos);
        let duty = std::mem::take(&mut ticks.duty);
        let log_time_nanos = std::mem::take(&mut ticks.log_time_nanos);
        drop(ticks);
        let counts_per_rad = calibration.joints.each_ref().map(|c| c.counts_per_rad);
        // Joint by joint, side by side: the angles (whether an edge came in a tick is in the
        // sample times) and the sample times, each joint's columns dropped once converted.
        let log = &log_time_nanos;
        let joints: Vec<(Vec<f64>, Vec<f64>)> = counts
            .into_iter()
            .zip(sample_nanos)
            .zip(counts_per_rad)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|((counts, sample), counts_per_rad)| {
                let q = sampled_angles_rad(&counts, |k| sample[k] != log[k], counts_per_rad);
                (q, secs(&sample, t0))
            })
            .collect();
        let hold_times_secs = secs(&log_time_nanos, t0);
        let (measured_q_rad, sample_times_secs): (Vec<_>, Vec<_>) = joints.into_iter().unzip();
        let to_array = |v: Vec<Vec<f64>>| -> [Vec<f64>; JOINT_COUNT] {
            v.try_into().expect("one column per joint")
        };
        let (measured_q_rad, sample_times_secs) =
            (to_array(measured_q_rad), to_array(sample_times_secs));
        let data = ReplayData {
            hold_times_secs,
            sample_times_secs,
            duty,
            measured_q_rad,
            loop_rate_hz: recorder.loop_rate_hz,
            count_rad: counts_per_rad.map(|c| 1.0 / c),
            joint_names: calibration.joints.map(|c| c.name),
        };
        Ok((data, log_time_nanos))
    }

    pub fn len(&self) -> usize {
        self.hold_times_secs.len()
    }

    /// The ticks `range` alone (times stay measured from the recording's first sample): the
    /// part of a recording the fit sees, or the held-out part it is scored on. The duty before
    /// the first tick of the part is taken as 0 by the replay, so a delayed duty is wrong for the
    /// first δ of it.
    pub fn slice(&self, range: std::ops::Range<usize>) -> ReplayData {
        let part = |v: &[f64]| v[range.clone()].to_vec();
        ReplayData {
            hold_times_secs: part(&self.hold_times_secs),
            sample_times_secs: std::array::from_fn(|j| part(&self.sample_times_secs[j])),
            duty: std::array::from_fn(|j| self.duty[j][range.clone()].to_vec()),
            measured_q_rad: std::array::from_fn(|j| part(&self.measured_q_rad[j])),
            loop_rate_hz: self.loop_rate_hz,
            count_rad: self.count_rad,
            joint_names: self.joint_names.clone(),
        }
    }

    /// The first tick at or after `secs` from the first sample (`len()` if none).
    pub fn tick_at(&self, secs: f64) -> usize {
        self.hold_times_secs.partition_point(|&t| t < secs)
    }

    /// The recording's length, s.
    pub fn duration_secs(&self) -> f64 {
        match (self.hold_times_secs.first(), self.hold_times_secs.last()) {
            (Some(a), Some(b)) => b - a,
            _ => 0.0,
        }
    }

    /// The longest RK4 step of the replay, s.
    pub fn max_step_secs(&self) -> f64 {
        MAX_STEP_PERIODS / self.loop_rate_hz
    }

    /// The replay's view of the data.
    pub fn input(&self) -> ReplayInput<'_> {
        ReplayInput {
            hold_times_secs: &self.hold_times_secs,
            duty: std::array::from_fn(|j| self.duty[j].as_slice()),
            sample_times_secs: std::array::from_fn(|j| self.sample_times_secs[j].as_slice()),
            measured_q_rad: std::array::from_fn(|j| self.measured_q_rad[j].as_slice()),
        }
    }
}

/// The two records the replay reads: the loop rate and the calibration.
fn records(rec: &Recording) -> Result<(RecorderRecord, CalibrationRecord)> {
    let in_file = || format!("in {}", rec.path.display());
    let recorder =
        RecorderRecord::from_metadata(rec.record(META_RECORDER)?).with_context(in_file)?;
    let calibration =
        CalibrationRecord::from_metadata(rec.record(META_CALIBRATION)?).with_context(in_file)?;
    Ok((recorder, calibration))
}

/// Times in seconds from `t0_nanos`.
fn secs(nanos: &[i64], t0_nanos: i64) -> Vec<f64> {
    nanos
        .iter()
        .map(|&t| (t - t0_nanos) as f64 * 1e-9)
        .collect()
}
