//! The `dynamics` integration tests, one binary (ripgrep style). Index:
//!
//! - `table_iv`: the paper's Table IV, all 30 values, within 1e-4.
//! - `euler_lagrange`: L = T − V built from kinematics alone, differentiated numerically,
//!   against the closed-form inverse dynamics, planar and spatial.
//! - `energy`: conservation at zero torque with the adaptive integrator.
//! - `structure`: M symmetric positive definite, Ṁ − 2C skew, inverse(forward(τ)) = τ.
//! - `planar_vs_spatial`: the two models agree where they coincide.
//! - `motor`: the motor model reproduces its published stall torque and no-load speed; decay
//!   modes; encoder counts.
//! - `delay_blend`: a duty changing within a step (an actuation delay): the blended derivative is
//!   the duty command for one duty, and one blended RK4 step follows the split step within its
//!   bound.
//! - `current_limit`: the L298N's limit: stall current at full duty is the limit, it never raises
//!   torque, `None` is the bare bridge bit for bit.
//! - `friction_ladder`: the default level is the model before the ladder bit for bit; the
//!   Stribeck curve's continuity, breakaway and limits; stiction's slipping branch.
//! - `stiction`: a held joint sticks (where smoothed Coulomb creeps), breaks away at the torque
//!   its parameters say, holds against a slipping neighbour, settles within v·T_s, does not walk
//!   under reversing loads; steps too long for T_s are refused.
//! - `dissipation`: at zero duty the drives' power is never positive at any level, and RK4 at
//!   2 ms and 1 ms never raises T + V beyond its own error (or, on a stick-slip stop, its bound).
//! - `rk4_stability`: one RK4 step per tick (2 ms, 1 ms; for stiction also 1.25·T_s and the
//!   T_s/4 sub-step) stays bounded, does not chatter and follows a fine reference, at every level.
//! - `integrators`: convergence orders of RK4 and Dormand-Prince, held-command schedules.
//! - `quadruped`: hips at the body corners, mirrored right legs.

mod current_limit;
mod delay_blend;
mod dissipation;
mod energy;
mod euler_lagrange;
mod friction_ladder;
mod integrators;
mod motor;
mod planar_vs_spatial;
mod quadruped;
mod rk4_stability;
mod stiction;
mod structure;
mod table_iv;

use dynamics::{Vector3, nalgebra::SVector};

/// A deterministic pseudo-random sequence (SplitMix64) so tests need no extra crates.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn vector3(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(lo, hi),
            self.uniform(lo, hi),
            self.uniform(lo, hi),
        )
    }
}

#[allow(dead_code)]
pub fn max_abs<const N: usize>(v: &SVector<f64, N>) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}
