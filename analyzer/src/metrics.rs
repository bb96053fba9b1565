//! How far the prediction is from the measurement: per joint (rad) and per link end (m); and for
//! an open-loop prediction, how long it stays useful.

use dynamics::{JointAngles, LegModel, Vector3};
use rayon::prelude::*;
use serde::Serialize;

use minibot_log::JOINT_COUNT;

/// RMSE and largest error of one series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    pub rmse: f64,
    pub max: f64,
    pub samples: usize,
}

impl ErrorStats {
    fn from_errors(errors: impl Iterator<Item = f64>) -> Self {
        let mut acc = Accumulator::default();
        errors.for_each(|e| acc.push(e));
        acc.finish()
    }
}

/// [`ErrorStats`] summed one error at a time (in order, so a series gives the same sums however
/// it is fed): several series in one pass over the ticks, none of them stored.
#[derive(Default)]
struct Accumulator {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl Accumulator {
    fn push(&mut self, e: f64) {
        self.sum_sq += e * e;
        // `f64::max` would skip a NaN; a diverged prediction must show, not read as 0.
        if !(e.abs() <= self.max) {
            self.max = e.abs();
        }
        self.n += 1;
    }

    /// Adds the sums of a later part of the same series.
    fn merge(&mut self, later: &Accumulator) {
        self.sum_sq += later.sum_sq;
        if !(later.max <= self.max) {
            self.max = later.max;
        }
        self.n += later.n;
    }

    fn finish(&self) -> ErrorStats {
        ErrorStats {
            rmse: if self.n == 0 {
                f64::NAN
            } else {
                (self.sum_sq / self.n as f64).sqrt()
            },
            max: self.max,
            samples: self.n,
        }
    }
}

/// The errors of one prediction against the measurement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Per joint: predicted − measured angle, rad.
    pub joint_rad: [ErrorStats; JOINT_COUNT],
    /// Per link end O2, O3, O4: distance between predicted and measured position, m.
    pub link_end_m: [ErrorStats; 3],
}

/// Parts the link ends' ticks are summed in (see [`compute`]): enough for the cores to share
/// the work beside the diagnosis's three joints.
const LINK_END_PARTS: usize = 4;

/// Errors of `predicted` against `measured` (per joint, one value per tick), with the link ends
/// from `model`'s kinematics.
pub fn compute<M: LegModel + Sync>(
    model: &M,
    measured: [&[f64]; JOINT_COUNT],
    predicted: [&[f64]; JOINT_COUNT],
) -> Metrics {
    let n = measured[0].len();
    let joint_rad = std::array::from_fn(|j| {
        ErrorStats::from_errors((0..n).map(|k| predicted[j][k] - measured[j][k]))
    });
    // The link ends (two forward kinematics per tick) in LINK_END_PARTS fixed parts of the
    // ticks, side by side, their sums added in part order: the same figures on any number of
    // cores.
    let part_ticks = n.div_ceil(LINK_END_PARTS).max(1);
    let parts: Vec<[Accumulator; 3]> = (0..n)
        .step_by(part_ticks)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|start| {
            let mut distances: [Accumulator; 3] = Default::default();
            for k in start..(start + part_ticks).min(n) {
                let qm = Vector3::from_fn(|j, _| measured[j][k]);
                let qp = Vector3::from_fn(|j, _| predicted[j][k]);
                // The prediction is near the measurement: its trig is moved from the
                // measurement's (`JointAngles::moved_to`, within an ulp of libm's; a prediction
                // more than 1/16 rad off gets libm's).
                let measured_angles = JointAngles::new(qm);
                let (om, op) = (
                    model.link_ends_at(&measured_angles),
                    model.link_ends_at(&measured_angles.moved_to(qp)),
                );
                for (i, d) in distances.iter_mut().enumerate() {
                    d.push((op[i + 1] - om[i + 1]).norm());
                }
            }
            distances
        })
        .collect();
    let link_end_m = std::array::from_fn(|i| {
        let mut total = Accumulator::default();
        for part in &parts {
            total.merge(&part[i]);
        }
        total.finish()
    });
    Metrics {
        joint_rad,
        link_end_m,
    }
}

/// The open-loop error below [`OPEN_LOOP_THRESHOLD_RAD`] by default: beyond 0.1 rad (6°) a
/// prediction of this leg has lost its phase, and an RMSE that goes on counting it only says how
/// far it spun off.
pub const OPEN_LOOP_THRESHOLD_RAD: f64 = 0.1;

/// How long an open-loop prediction of one joint stays within a threshold of the measurement,
/// and how close it is over that span: the figures that mean something when the prediction of a
/// frictional, nearly chaotic leg eventually spins off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OpenLoopSpan {
    pub threshold_rad: f64,
    /// Time from the start until |error| first exceeds the threshold, s; the whole recording's
    /// length when it never does (`exceeded` false).
    pub within_secs: f64,
    pub exceeded: bool,
    /// RMSE over that span (the samples before the first exceedance), rad.
    pub rmse_rad: f64,
    /// Largest |error| over that span, rad (at most the threshold).
    pub max_rad: f64,
    pub samples: usize,
}

impl OpenLoopSpan {
    /// From the errors (predicted − measured) at `times_secs` (from the run's start).
    pub fn new(times_secs: &[f64], errors: impl Iterator<Item = f64>, threshold_rad: f64) -> Self {
        let t0 = times_secs.first().copied().unwrap_or(0.0);
        let mut within = Accumulator::default();
        let mut exceeded_at = None;
        for (k, e) in errors.enumerate() {
            if exceeds(e, threshold_rad) {
                exceeded_at = Some(k);
                break;
            }
            within.push(e);
        }
        let stats = within.finish();
        let within_secs = match exceeded_at {
            Some(k) => times_secs[k] - t0,
            None => times_secs.last().map_or(0.0, |t| t - t0),
        };
        Self {
            threshold_rad,
            within_secs,
            exceeded: exceeded_at.is_some(),
            rmse_rad: stats.rmse,
            max_rad: stats.max,
            samples: stats.samples,
        }
    }
}

/// Whether an open-loop error ends the span: past the threshold, or NaN (a diverged
/// prediction). The one rule of [`OpenLoopSpan::new`] and [`SpanWatch`].
fn exceeds(error_rad: f64, threshold_rad: f64) -> bool {
    !(error_rad.abs() <= threshold_rad)
}

/// Per joint, the open-loop span of `predicted` against `measured`, over the ticks predicted
/// (`predicted` may stop before the recording does: see [`SpanWatch`]).
pub fn open_loop_spans(
    times_secs: &[f64],
    measured: [&[f64]; JOINT_COUNT],
    predicted: [&[f64]; JOINT_COUNT],
    threshold_rad: f64,
) -> [OpenLoopSpan; JOINT_COUNT] {
    std::array::from_fn(|j| {
        let predicted = predicted[j];
        OpenLoopSpan::new(
            &times_secs[..predicted.len()],
            predicted.iter().zip(measured[j]).map(|(p, m)| p - m),
            threshold_rad,
        )
    })
}

/// Watches an open-loop prediction as it grows: once every joint's error has passed the
/// threshold somewhere, every [`OpenLoopSpan`] is known, and predicting on changes none of them.
/// Each call looks only at the ticks added since the last one.
#[derive(Debug, Clone)]
pub struct SpanWatch {
    threshold_rad: f64,
    /// Per joint, the ticks looked at so far, and whether one of them passed the threshold.
    scanned: [usize; JOINT_COUNT],
    passed: [bool; JOINT_COUNT],
}

impl SpanWatch {
    pub fn new(threshold_rad: f64) -> Self {
        Self {
            threshold_rad,
            scanned: [0; JOINT_COUNT],
            passed: [false; JOINT_COUNT],
        }
    }

    /// Whether every joint of `predicted` (a prefix of the prediction, growing between calls)
    /// has passed the threshold against `measured`.
    pub fn every_joint_passed(
        &mut self,
        measured: [&[f64]; JOINT_COUNT],
        predicted: [&[f64]; JOINT_COUNT],
    ) -> bool {
        for j in 0..JOINT_COUNT {
            if !self.passed[j] {
                let from = self.scanned[j];
                self.passed[j] = predicted[j][from..]
                    .iter()
                    .zip(&measured[j][from..])
                    .any(|(p, m)| exceeds(p - m, self.threshold_rad));
                self.scanned[j] = predicted[j].len();
            }
        }
        self.passed.iter().all(|&p| p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use dynamics::{LegParams, SpatialLeg};

    #[test]
    fn rmse_and_max_by_hand() {
        let s = ErrorStats::from_errors([3.0, -4.0].into_iter());
        approx::assert_relative_eq!(s.rmse, (12.5f64).sqrt(), epsilon = 1e-15);
        assert_eq!(s.max, 4.0);
        assert_eq!(s.samples, 2);
    }

    #[test]
    fn the_open_loop_span_ends_at_the_first_exceedance() {
        let t = [0.0, 0.5, 1.0, 1.5, 2.0];
        // Within 0.1 rad for the first 1.5 s, then spun off (and back, which does not count).
        let s = OpenLoopSpan::new(&t, [0.0, 0.05, -0.05, 0.3, 0.0].into_iter(), 0.1);
        assert_eq!((s.within_secs, s.exceeded, s.samples), (1.5, true, 3));
        approx::assert_relative_eq!(s.rmse_rad, (0.005f64 / 3.0).sqrt(), epsilon = 1e-15);
        assert_eq!(s.max_rad, 0.05);
        let never = OpenLoopSpan::new(&t, [0.01; 5].into_iter(), 0.1);
        assert_eq!(
            (never.within_secs, never.exceeded, never.samples),
            (2.0, false, 5)
        );
        let nan = OpenLoopSpan::new(&t, [0.0, f64::NAN, 0.0, 0.0, 0.0].into_iter(), 0.1);
        assert_eq!((nan.within_secs, nan.exceeded), (0.5, true));
    }

    #[test]
    fn the_watch_tells_when_every_joint_has_passed_as_the_prediction_grows() {
        let measured = [0.0; 6];
        let (calm, off) = ([0.0; 6], [0.0, 0.0, 0.2, 0.0, 0.0, 0.0]);
        let late = [0.0, 0.0, 0.0, 0.0, f64::NAN, 0.0];
        let mut watch = SpanWatch::new(0.1);
        let m = [&measured[..], &measured[..], &measured[..]];
        // After 2 ticks nothing passed; after 4, joints 0 and 1 (at tick 2) but not 2.
        assert!(!watch.every_joint_passed(m, [&off[..2], &off[..2], &late[..2]]));
        assert!(!watch.every_joint_passed(m, [&off[..4], &off[..4], &late[..4]]));
        // The NaN at tick 4 counts, as it does for the span.
        assert!(watch.every_joint_passed(m, [&off[..5], &off[..5], &late[..5]]));
        let mut never = SpanWatch::new(0.1);
        assert!(!never.every_joint_passed(m, [&calm[..], &off[..], &off[..]]));
        // The spans over a prefix that far are the spans over the whole prediction.
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let whole = open_loop_spans(&t, m, [&off, &off, &late], 0.1);
        let prefix = open_loop_spans(&t, m, [&off[..5], &off[..5], &late[..5]], 0.1);
        assert_eq!(whole, prefix);
    }

    #[test]
    fn a_knee_offset_moves_only_the_foot() {
        let model = SpatialLeg::new(LegParams::si());
        let zeros = vec![0.0; 4];
        let knee = vec![0.1; 4];
        let m = compute(&model, [&zeros, &zeros, &zeros], [&zeros, &zeros, &knee]);
        assert_eq!(m.joint_rad[2].max, 0.1);
        assert_eq!(m.link_end_m[0].max, 0.0);
        assert_eq!(m.link_end_m[1].max, 0.0);
        // The shank (0.165 m) turned by 0.1 rad: the foot moves by the chord 2·L3·sin(0.05).
        approx::assert_relative_eq!(
            m.link_end_m[2].max,
            2.0 * 0.165 * 0.05f64.sin(),
            epsilon = 1e-12
        );
    }
}
