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
    #[cfg(test)]
    fn from_errors(errors: impl Iterator<Item = f64>) -> Self {
        let mut acc = Accumulator::default();
        errors.for_each(|e| acc.push(e));
        acc.finish()
    }
}

/// [`ErrorStats`] summed one error at a time (in order, so a series gives the same sums however
/// it is fed): several series in one pass over the ticks, none of them stored.
#[derive(Debug, Default)]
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
/// from `model`'s kinematics: [`MetricsSums`] of one part, the whole series.
#[cfg(test)]
pub fn compute<M: LegModel + Sync>(
    model: &M,
    measured: [&[f64]; JOINT_COUNT],
    predicted: [&[f64]; JOINT_COUNT],
) -> Metrics {
    let mut sums = MetricsSums::default();
    sums.add(model, measured, predicted);
    sums.finish()
}

/// [`Metrics`] summed part by part in tick order (each part's errors, none of them stored).
#[derive(Default)]
pub struct MetricsSums {
    joint_rad: [Accumulator; JOINT_COUNT],
    link_end_m: [Accumulator; 3],
}

impl MetricsSums {
    /// Sums the errors of the ticks of one part (after the parts before it): `predicted`
    /// against `measured`, one value per tick of the part in each.
    pub fn add<M: LegModel + Sync>(
        &mut self,
        model: &M,
        measured: [&[f64]; JOINT_COUNT],
        predicted: [&[f64]; JOINT_COUNT],
    ) {
        let n = measured[0].len();
        for (j, sums) in self.joint_rad.iter_mut().enumerate() {
            (0..n).for_each(|k| sums.push(predicted[j][k] - measured[j][k]));
        }
        // The link ends (two forward kinematics per tick) in LINK_END_PARTS fixed parts of the
        // ticks, side by side, their sums added in part order: the same figures on any number
        // of cores.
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
                    // measurement's (`JointAngles::moved_to`, within an ulp of libm's; a
                    // prediction more than 1/16 rad off gets libm's).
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
        for part in &parts {
            for (total, d) in self.link_end_m.iter_mut().zip(part) {
                total.merge(d);
            }
        }
    }

    pub fn finish(&self) -> Metrics {
        Metrics {
            joint_rad: self.joint_rad.each_ref().map(Accumulator::finish),
            link_end_m: self.link_end_m.each_ref().map(Accumulator::finish),
        }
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
    #[cfg(test)]
    pub fn new(times_secs: &[f64], errors: impl Iterator<Item = f64>, threshold_rad: f64) -> Self {
        let mut sums = SpanSums::new(threshold_rad);
        for (&t, e) in times_secs.iter().zip(errors) {
            sums.push(t, e);
            if sums.exceeded() {
                break;
            }
        }
        sums.finish()
    }
}

/// An [`OpenLoopSpan`] summed as the prediction comes, tick by tick: the errors up to the first
/// exceedance, none of them stored.
#[derive(Debug, Default)]
pub struct SpanSums {
    threshold_rad: f64,
    /// The run's first time and the last one pushed, s.
    times_secs: Option<(f64, f64)>,
    within: Accumulator,
    exceeded_at_secs: Option<f64>,
}

impl SpanSums {
    pub fn new(threshold_rad: f64) -> Self {
        Self {
            threshold_rad,
            ..Default::default()
        }
    }

    /// The error (predicted − measured) at the next tick, at `t_secs`; nothing after the first
    /// exceedance counts.
    pub fn push(&mut self, t_secs: f64, error_rad: f64) {
        if self.exceeded() {
            return;
        }
        let t0 = self.times_secs.map_or(t_secs, |(t0, _)| t0);
        self.times_secs = Some((t0, t_secs));
        if exceeds(error_rad, self.threshold_rad) {
            self.exceeded_at_secs = Some(t_secs);
        } else {
            self.within.push(error_rad);
        }
    }

    /// Whether an error has passed the threshold: the span is known.
    pub fn exceeded(&self) -> bool {
        self.exceeded_at_secs.is_some()
    }

    pub fn finish(&self) -> OpenLoopSpan {
        let stats = self.within.finish();
        let (t0, last) = self.times_secs.unwrap_or((0.0, 0.0));
        OpenLoopSpan {
            threshold_rad: self.threshold_rad,
            within_secs: self.exceeded_at_secs.unwrap_or(last) - t0,
            exceeded: self.exceeded(),
            rmse_rad: stats.rmse,
            max_rad: stats.max,
            samples: stats.samples,
        }
    }
}

/// Whether an open-loop error ends the span: past the threshold, or NaN (a diverged
/// prediction). The one rule of [`SpanSums`].
fn exceeds(error_rad: f64, threshold_rad: f64) -> bool {
    !(error_rad.abs() <= threshold_rad)
}

/// Per joint, the open-loop span of `predicted` against `measured`, over the ticks predicted
/// (`predicted` may stop before the recording does, once every joint's span is known).
#[cfg(test)]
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
    fn the_span_summed_tick_by_tick_is_known_at_its_first_exceedance() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let late = [0.0, 0.01, 0.0, -0.02, f64::NAN, 0.0];
        let mut sums = SpanSums::new(0.1);
        for k in 0..4 {
            sums.push(t[k], late[k]);
            assert!(!sums.exceeded(), "tick {k}");
        }
        // The NaN at tick 4 ends it, as it ends the span; what comes after does not count.
        sums.push(t[4], late[4]);
        assert!(sums.exceeded());
        sums.push(t[5], 0.5);
        let span = sums.finish();
        assert_eq!(span, OpenLoopSpan::new(&t, late.into_iter(), 0.1));
        assert_eq!((span.within_secs, span.samples), (4.0, 4));
        // Never exceeded: the span runs to the last tick pushed.
        let mut calm = SpanSums::new(0.1);
        for &ti in &t[..3] {
            calm.push(ti, 0.05);
        }
        assert_eq!(
            (calm.finish().within_secs, calm.finish().exceeded),
            (2.0, false)
        );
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
