//! Quadrature encoder on the motor shaft, read at the joint.

use std::f64::consts::TAU;

/// A quadrature encoder on the motor shaft of a gearmotor.
///
/// One quadrature cycle gives four counts (×4 decoding), so one output revolution gives
/// `cycles_per_motor_rev · 4 · gear_ratio` counts. Pololu's "64 CPR" encoder on the 37D motor is
/// 16 cycles (64 counts) per motor revolution: 3200 counts per output revolution at 50:1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder {
    /// Quadrature cycles per motor revolution (one cycle = 4 counts). Default 16.
    pub cycles_per_motor_rev: f64,
    /// Gear ratio between motor and joint. Default 50.
    pub gear_ratio: f64,
    /// Counts decrease when the joint angle increases (A and B swapped). Default false.
    pub inverted: bool,
}

impl Default for Encoder {
    fn default() -> Self {
        Self {
            cycles_per_motor_rev: 16.0,
            gear_ratio: 50.0,
            inverted: false,
        }
    }
}

impl Encoder {
    /// Counts per output revolution, CPR·4·N.
    pub fn counts_per_output_rev(&self) -> f64 {
        self.cycles_per_motor_rev * 4.0 * self.gear_ratio
    }

    /// Counts per radian of joint angle, signed by the direction.
    pub fn counts_per_rad(&self) -> f64 {
        let sign = if self.inverted { -1.0 } else { 1.0 };
        sign * self.counts_per_output_rev() / TAU
    }

    /// The count an ideal encoder shows at joint angle `q_rad` (zero at q = 0): the number of
    /// edges passed, so the angle is quantised down to the count below.
    pub fn counts_from_angle(&self, q_rad: f64) -> i64 {
        (q_rad * self.counts_per_rad()).floor() as i64
    }

    /// The joint angle of a count, rad.
    pub fn angle_from_counts(&self, counts: i64) -> f64 {
        counts as f64 / self.counts_per_rad()
    }

    /// The size of one count, rad.
    pub fn resolution_rad(&self) -> f64 {
        TAU / self.counts_per_output_rev()
    }
}
