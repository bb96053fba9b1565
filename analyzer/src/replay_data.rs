//! A recording in the form the replay takes, built once for `analyzer RUN.mcap` and for
//! `analyzer fit`: times in seconds from the first sample, duty per tick, measured angles from the
//! counts with the file's calibration (the angle each count stands for at its sample time:
//! `minibot_log::sampled_angles_rad`), and the longest integration step (the recorder's sim leg
//! sub-steps a hold longer than four loop periods, a stall; so does the replay).

use anyhow::{Context, Result};
use minibot_log::{
    CalibrationRecord, JOINT_COUNT, META_CALIBRATION, META_RECORDER, RecorderRecord, Recording,
    Ticks, sampled_angles_rad_after,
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
        Ok(TickConverter::new(rec)?.convert(rec.ticks.clone()).0)
    }

    pub fn len(&self) -> usize {
        self.hold_times_secs.len()
    }

    /// Replay data of no ticks, with this one's loop rate, counts and joint names.
    #[cfg(test)]
    pub fn empty_like(&self) -> ReplayData {
        Self::without_ticks(self.loop_rate_hz, self.count_rad, self.joint_names.clone())
    }

    fn without_ticks(
        loop_rate_hz: f64,
        count_rad: [f64; JOINT_COUNT],
        joint_names: [String; JOINT_COUNT],
    ) -> ReplayData {
        ReplayData {
            hold_times_secs: Vec::new(),
            sample_times_secs: Default::default(),
            duty: Default::default(),
            measured_q_rad: Default::default(),
            loop_rate_hz,
            count_rad,
            joint_names,
        }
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

/// Converts a recording's ticks into replay data block by block, as they are read
/// (`Recording::open_in_blocks`): the blocks' replay data, one after the other, are the replay
/// data of the whole recording.
pub struct TickConverter {
    loop_rate_hz: f64,
    counts_per_rad: [f64; JOINT_COUNT],
    joint_names: [String; JOINT_COUNT],
    /// The first tick's log time, ns: times are measured from there.
    t0_nanos: Option<i64>,
    /// Each joint's count at the last tick converted (whether the next one moved).
    last_counts: [Option<i64>; JOINT_COUNT],
}

impl TickConverter {
    /// For the ticks of `rec`, which passed `require_joints`.
    pub fn new(rec: &Recording) -> Result<TickConverter> {
        let (recorder, calibration) = records(rec)?;
        Ok(TickConverter {
            loop_rate_hz: recorder.loop_rate_hz,
            counts_per_rad: calibration.joints.each_ref().map(|c| c.counts_per_rad),
            joint_names: calibration.joints.map(|c| c.name),
            t0_nanos: None,
            last_counts: [None; JOINT_COUNT],
        })
    }

    /// The next block of ticks, converted (each column dropped once converted; the joints side
    /// by side: two cores, 0.12 → 0.08 s on the hour), and its log times.
    pub fn convert(&mut self, mut ticks: Ticks) -> (ReplayData, Vec<i64>) {
        let Some(&first) = ticks.log_time_nanos.first() else {
            return (self.empty(), Vec::new());
        };
        let t0 = *self.t0_nanos.get_or_insert(first);
        let counts = std::mem::take(&mut ticks.counts);
        let sample_nanos = std::mem::take(&mut ticks.sample_time_nanos);
        let duty = std::mem::take(&mut ticks.duty);
        let log_time_nanos = std::mem::take(&mut ticks.log_time_nanos);
        drop(ticks);
        let previous = self.last_counts;
        self.last_counts = std::array::from_fn(|j| counts[j].last().copied());
        // Joint by joint, side by side: the angles (whether an edge came in a tick is in the
        // sample times) and the sample times, each joint's columns dropped once converted.
        let log = &log_time_nanos;
        let joints: Vec<(Vec<f64>, Vec<f64>)> = counts
            .into_iter()
            .zip(sample_nanos)
            .zip(self.counts_per_rad)
            .zip(previous)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|(((counts, sample), counts_per_rad), previous)| {
                let edge_in_tick = |k: usize| sample[k] != log[k];
                let q = sampled_angles_rad_after(previous, &counts, edge_in_tick, counts_per_rad);
                (q, secs(&sample, t0))
            })
            .collect();
        let (measured_q_rad, sample_times_secs): (Vec<_>, Vec<_>) = joints.into_iter().unzip();
        let to_array = |v: Vec<Vec<f64>>| -> [Vec<f64>; JOINT_COUNT] {
            v.try_into().expect("one column per joint")
        };
        let data = ReplayData {
            hold_times_secs: secs(&log_time_nanos, t0),
            sample_times_secs: to_array(sample_times_secs),
            duty,
            measured_q_rad: to_array(measured_q_rad),
            ..self.empty()
        };
        (data, log_time_nanos)
    }

    /// Replay data of no ticks, with the recording's loop rate, counts and joint names.
    pub fn empty(&self) -> ReplayData {
        ReplayData::without_ticks(
            self.loop_rate_hz,
            self.counts_per_rad.map(|c| 1.0 / c),
            self.joint_names.clone(),
        )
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
