//! Joint angles with their sines and cosines, so the model can be evaluated at angles close
//! to ones whose trig is already known without calling `sin_cos` again.
//!
//! An RK4 step evaluates the model at four states whose angles are within h·|q̇| of each
//! other (a few mrad at the control rate). With the step's start known, each later stage's
//! sines and cosines follow from the angle-addition theorem with short series for the small
//! increment δ:
//!
//! ```text
//! sin(q + δ) = sin q + (cos q·sin δ − sin q·(1 − cos δ))
//! cos(q + δ) = cos q − (sin q·sin δ + cos q·(1 − cos δ))
//! sin δ = δ − δ³/3! + δ⁵/5! − δ⁷/7! + δ⁹/9!
//! 1 − cos δ = δ²/2! − δ⁴/4! + δ⁶/6! − δ⁸/8! + δ¹⁰/10!
//! ```
//!
//! For |δ| ≤ [`JointAngles::MAX_MOVE_RAD`] the series' truncation is below 1.5e-21 (δ¹¹/11!),
//! so the result is within about one ulp of `sin_cos(q + δ)` (the tests hold it to 1.2e-16);
//! a larger move calls `sin_cos`. The sum is arranged as a correction to sin q so that nothing
//! cancels: `1 − cos δ` is summed directly, never formed as a difference.
//!
//! In the analyzer's replay this leaves one `sin_cos` set per RK4 step where there were four
//! (eight when the step carries the flow's Jacobian): 0.85× the k-step's time on an hour at
//! 1 kHz (docs/analyzer.md).

use nalgebra::Vector3;

/// Joint angles and their sines and cosines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointAngles {
    /// The angles, rad.
    pub q_rad: Vector3<f64>,
    /// sin of each angle.
    pub sin: Vector3<f64>,
    /// cos of each angle.
    pub cos: Vector3<f64>,
}

impl JointAngles {
    /// The largest move, rad, that [`JointAngles::moved_to`] makes by the addition theorem;
    /// a joint that moved further gets `sin_cos` (2⁻⁴: 16× an RK4 stage at 20 rad/s and 2 ms).
    pub const MAX_MOVE_RAD: f64 = 0.0625;

    /// The angles `q_rad` with libm's `sin_cos` of each.
    pub fn new(q_rad: Vector3<f64>) -> Self {
        let mut sin = Vector3::zeros();
        let mut cos = Vector3::zeros();
        for j in 0..3 {
            (sin[j], cos[j]) = q_rad[j].sin_cos();
        }
        Self { q_rad, sin, cos }
    }

    /// The angles `q_rad`, with sines and cosines by the addition theorem from these (see the
    /// module doc); a joint that has not moved keeps its values to the bit.
    pub fn moved_to(&self, q_rad: Vector3<f64>) -> Self {
        let mut moved = *self;
        moved.q_rad = q_rad;
        for j in 0..3 {
            let delta = q_rad[j] - self.q_rad[j];
            if delta == 0.0 {
                continue;
            }
            if !(delta.abs() <= Self::MAX_MOVE_RAD) {
                (moved.sin[j], moved.cos[j]) = q_rad[j].sin_cos();
                continue;
            }
            let (sin_delta, versine) = small_sin_versine(delta);
            let (s, c) = (self.sin[j], self.cos[j]);
            moved.sin[j] = s + (c * sin_delta - s * versine);
            moved.cos[j] = c - (s * sin_delta + c * versine);
        }
        moved
    }
}

/// (sin δ, 1 − cos δ) for |δ| ≤ [`JointAngles::MAX_MOVE_RAD`]: their Taylor series to δ⁹
/// and δ¹⁰, by Horner in δ² with the leading terms (δ and δ²/2) added last, whole.
fn small_sin_versine(delta: f64) -> (f64, f64) {
    const SIN: [f64; 4] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0];
    const VERSINE: [f64; 4] = [-1.0 / 24.0, 1.0 / 720.0, -1.0 / 40_320.0, 1.0 / 3_628_800.0];
    let d2 = delta * delta;
    let horner = |c: &[f64; 4]| c.iter().rev().fold(0.0, |acc, &k| acc * d2 + k);
    let sin = delta + delta * d2 * horner(&SIN);
    let versine = 0.5 * d2 + d2 * d2 * horner(&VERSINE);
    (sin, versine)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Within 1.2e-16 of libm's `sin_cos` at the moved angle, over bases out to ±300 rad
    /// (an open loop that spun off) and moves up to the limit in either direction.
    #[test]
    fn moved_angles_have_libms_sines_and_cosines_to_within_an_ulp() {
        let mut worst: f64 = 0.0;
        let mut base = -300.0;
        while base < 300.0 {
            let from = JointAngles::new(Vector3::repeat(base));
            for i in -64..=64 {
                let delta = JointAngles::MAX_MOVE_RAD * f64::from(i) / 64.0 * 0.999_7;
                let q = Vector3::new(base + delta, base + delta * 1e-3, base - delta * 0.37);
                let moved = from.moved_to(q);
                let exact = JointAngles::new(q);
                assert_eq!(moved.q_rad, q);
                worst = worst
                    .max((moved.sin - exact.sin).amax())
                    .max((moved.cos - exact.cos).amax());
            }
            base += 0.013_7;
        }
        assert!(worst <= 1.2e-16, "worst {worst:e}");
    }

    /// The model at moved angles is the model at libm's to within rounding.
    #[test]
    fn the_plant_at_moved_angles_is_the_plant() {
        use crate::{JointActuator, LegParams, Plant, SpatialLeg};
        let plant = Plant::with_actuators(
            SpatialLeg::new(LegParams::si()),
            [JointActuator::default(); 3],
        );
        let duties = [(Vector3::new(0.4, -0.6, 0.2), 1.0)];
        let x = nalgebra::SVector::<f64, 6>::from_column_slice(&[0.3, -0.8, 1.1, 2.5, -3.0, 4.0]);
        let from = JointAngles::new(x.fixed_rows::<3>(0).into_owned());
        assert_eq!(
            plant.derivative_blended_at(&x, &duties, &from),
            plant.derivative_blended(&x, &duties)
        );
        for step in [1e-9, 1e-4, 0.01, 0.06] {
            let mut y = x;
            for j in 0..3 {
                y[j] += step * (j as f64 - 0.8);
            }
            let moved = from.moved_to(y.fixed_rows::<3>(0).into_owned());
            let got = plant.derivative_blended_at(&y, &duties, &moved);
            let want = plant.derivative_blended(&y, &duties);
            let scale = want.amax();
            assert!(
                (got - want).amax() <= 1e-14 * scale,
                "{step}: {got} against {want}"
            );
        }
    }

    #[test]
    fn an_unmoved_joint_keeps_its_values_and_a_far_one_gets_libms() {
        let from = JointAngles::new(Vector3::new(0.3, -1.2, 2.0));
        let q = Vector3::new(0.3, -1.2 + 0.5, 2.0 + JointAngles::MAX_MOVE_RAD * 1.01);
        let moved = from.moved_to(q);
        let exact = JointAngles::new(q);
        assert_eq!((moved.sin[0], moved.cos[0]), (from.sin[0], from.cos[0]));
        assert_eq!(moved.sin.fixed_rows::<2>(1), exact.sin.fixed_rows::<2>(1));
        assert_eq!(moved.cos.fixed_rows::<2>(1), exact.cos.fixed_rows::<2>(1));
        let nan = from.moved_to(Vector3::new(f64::NAN, 0.3, 0.3));
        assert!(nan.sin[0].is_nan() && nan.cos[0].is_nan());
    }
}
