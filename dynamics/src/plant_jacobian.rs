//! ∂q̈/∂x of a driven plant without stick-slip joints: what the analyzer's state fit carries
//! along every simulation (`analyzer/src/replay/tangent.rs`), for less than the six evaluations
//! of the whole model that differencing it takes.
//!
//! With the drives' torque less friction τ(q̇) (joint i's depends on q̇_i alone, never on q) and
//! `(M(q) + diag(N²·J_m))·q̈ = τ(q̇) − C(q, q̇)·q̇ − G(q)`:
//!
//! ```text
//! ∂q̈/∂q_k ≈ (q̈(q + ε·e_k; τ) − q̈(q; τ)) / ε        τ held: the drives are not evaluated again
//! ∂q̈/∂q̇ = (M + diag(N²·J_m))⁻¹ · (diag(dτ_i/dq̇_i) − ∂(C·q̇)/∂q̇)
//! ∂(C·q̇)_i/∂q̇_l = Ṁ_il + (∂M/∂q_l·q̇)_i − (∂M/∂q_i·q̇)_l   (C·q̇ from the partials of M)
//! dτ_i/dq̇_i ≈ (τ_i(q̇ + h) − τ_i(q̇)) / h,   ε_k = 1e-7·max(|q_k|, 1), h_i = 1e-8·max(|q̇_i|, 1)
//! ```
//!
//! The position columns are the forward differences of the whole model to the bit (the drive
//! torque does not depend on q), as an RK4 stage evaluates it: the moved angles' sines and
//! cosines from x's by [`crate::JointAngles::moved_to`], so no column calls `sin_cos`; the
//! velocity columns need M and its partials once at q (from the same angles) and one more
//! evaluation of the drive torques, one scalar function per joint, differenced all three at
//! once.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::leg_model::inverse_spd;
use crate::leg_model::solve_spd;
use crate::{JointAngles, LegModel, LegState, Plant};

impl<M: LegModel> Plant<M> {
    /// ∂q̈/∂x at `x = [q; q̇]` under `duties` (as [`Plant::derivative_blended`] takes them):
    /// [∂q̈/∂q | ∂q̈/∂q̇], 1/s² and 1/s. `fx` is `derivative_blended_at(x, duties, angles)`,
    /// which a caller stepping the plant has already (an RK4 stage); `angles` are x's angles with
    /// their sines and cosines, and the moved angles' are taken from them
    /// ([`crate::JointAngles::moved_to`]). `None` without actuators, with a
    /// stick-slip joint (whose q̈ jumps at the stick band's edge) or for a command that does not
    /// suit the plant.
    pub fn acceleration_jacobian(
        &self,
        x: &SVector<f64, 6>,
        duties: &[(Vector3<f64>, f64)],
        fx: &SVector<f64, 6>,
        angles: &JointAngles,
    ) -> Option<SMatrix<f64, 3, 6>> {
        if self.actuators.is_none() || self.max_rk4_step_secs().is_some() {
            return None;
        }
        let state = LegState::from_vector(x);
        let (q, qd) = (state.q_rad, state.qd_rad_s);
        let torque_at = |qd: Vector3<f64>| {
            let y = LegState::new(q, qd);
            let command = self.blended_command(&y.to_vector(), duties)?;
            self.applied_torque_nm(&y, &command).ok()
        };
        let armature = self.armature_kg_m2();
        let mut jacobian = SMatrix::<f64, 3, 6>::zeros();

        // ∂q̈/∂q: the drive torque held, as `Plant::derivative_blended_at` computes q̈ (the
        // same bits), the moved angles' trig from x's.
        let tau = torque_at(qd)?;
        let qdd_at = |q: &Vector3<f64>| {
            let terms = self.model.dynamics_terms_at(&angles.moved_to(*q), &qd);
            let mass = terms.mass_matrix + Matrix3::from_diagonal(&armature);
            solve_spd(
                &mass,
                &(tau - terms.coriolis_torque_nm - terms.gravity_torque_nm),
            )
        };
        let qdd = fx.fixed_rows::<3>(3).into_owned();
        for k in 0..3 {
            let mut moved = q;
            moved[k] += 1e-7 * q[k].abs().max(1.0);
            // The step actually taken (q + ε is rounded), so the quotient is not off by it.
            let taken = moved[k] - q[k];
            jacobian.set_column(k, &((qdd_at(&moved) - qdd) / taken));
        }

        // ∂q̈/∂q̇ in closed form.
        let h = qd.map(|v| DRIVE_STEP * v.abs().max(1.0));
        let up = torque_at(qd + h)?;
        let (mass, [dm2, dm3]) = self.model.mass_matrix_with_partials_at(angles);
        let coriolis = coriolis_velocity_jacobian(&[dm2, dm3], &qd);
        let rhs = Matrix3::from_fn(|i, l| {
            let drive = if i == l {
                (up[i] - tau[i]) / ((qd[i] + h[i]) - qd[i])
            } else {
                0.0
            };
            drive - coriolis[(i, l)]
        });
        let inertia = mass + Matrix3::from_diagonal(&armature);
        jacobian
            .fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&(inverse_spd(&inertia) * rhs));
        Some(jacobian)
    }
}

/// The drive torques' forward-difference step, relative to max(|q̇|, 1): the friction's tanh
/// bends on the scale of ω_s (0.05 rad/s by default), so the truncation error is ~h/ω_s of the
/// slope (2e-7 here) while rounding stays at ~1e-16/h of the torque.
const DRIVE_STEP: f64 = 1e-8;

/// ∂(C·q̇)/∂q̇ from the partials of M (`[∂M/∂q2, ∂M/∂q3]`, ∂M/∂q1 = 0). With
/// `(C·q̇)_i = (Ṁ·q̇)_i − ½·q̇ᵀ·(∂M/∂q_i)·q̇` and `Ṁ = Σ_l ∂M/∂q_l·q̇_l`:
///
/// ```text
/// ∂(C·q̇)_i/∂q̇_l = Ṁ_il + (∂M/∂q_l·q̇)_i − (∂M/∂q_i·q̇)_l
/// ```
fn coriolis_velocity_jacobian(dm: &[Matrix3<f64>; 2], qd: &Vector3<f64>) -> Matrix3<f64> {
    let m_dot = dm[0] * qd[1] + dm[1] * qd[2];
    // Column l: ∂M/∂q_l·q̇ (zero for the first joint).
    let d_qd = [Vector3::zeros(), dm[0] * qd, dm[1] * qd];
    Matrix3::from_fn(|i, l| m_dot[(i, l)] + d_qd[l][i] - d_qd[i][l])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{JointActuator, LegParams, PlanarLeg, SpatialLeg};

    /// ∂q̈/∂x by central differences of the whole model, with a small step.
    fn by_differences<M: LegModel>(
        plant: &Plant<M>,
        x: &SVector<f64, 6>,
        duties: &[(Vector3<f64>, f64)],
    ) -> SMatrix<f64, 3, 6> {
        SMatrix::<f64, 3, 6>::from_fn(|r, c| {
            let h = 1e-6 * x[c].abs().max(1.0);
            let mut up = *x;
            let mut down = *x;
            up[c] += h;
            down[c] -= h;
            let (fu, fd) = (
                plant.derivative_blended(&up, duties),
                plant.derivative_blended(&down, duties),
            );
            (fu[r + 3] - fd[r + 3]) / (up[c] - down[c])
        })
    }

    fn check<M: LegModel>(plant: &Plant<M>, name: &str) {
        let states = [
            // Moving fast, slow (inside the friction's tanh), and at rest.
            SVector::<f64, 6>::from_column_slice(&[0.3, -0.8, 1.1, 2.5, -3.0, 4.0]),
            SVector::<f64, 6>::from_column_slice(&[-1.2, 0.4, -0.6, 0.02, -0.04, 0.01]),
            SVector::<f64, 6>::from_column_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ];
        let duties: [&[(Vector3<f64>, f64)]; 3] = [
            &[(Vector3::new(0.4, -0.6, 0.2), 1.0)],
            // A duty that changes within the step (the replay's delay), weights summing to 1.
            &[
                (Vector3::new(0.4, -0.6, 0.2), 0.3),
                (Vector3::new(-0.1, 0.9, 0.0), 0.7),
            ],
            // Full duty at rest: the 2 A limit clamps the current (no back-EMF term then).
            &[(Vector3::new(1.0, -1.0, 1.0), 1.0)],
        ];
        for x in &states {
            for d in duties {
                let angles = JointAngles::new(x.fixed_rows::<3>(0).into_owned());
                let fx = plant.derivative_blended_at(x, d, &angles);
                assert_eq!(fx, plant.derivative_blended(x, d));
                let got = plant.acceleration_jacobian(x, d, &fx, &angles).unwrap();
                let numeric = by_differences(plant, x, d);
                for c in 0..6 {
                    // Forward differences for ∂q̈/∂q: first order in their 1e-7 step.
                    let tolerance = if c < 3 { 1e-5 } else { 1e-6 };
                    let scale = numeric.column(c).amax().max(1.0);
                    assert!(
                        (got.column(c) - numeric.column(c)).amax() < tolerance * scale,
                        "{name} at {x:?} under {d:?}, column {c}: {got} against {numeric}"
                    );
                }
                // The position columns are the forward differences of the whole model, exactly.
                // The forward differences of the model as the RK4 stages evaluate it, the moved
                // angles' trig from x's.
                let f = |y: &SVector<f64, 6>| {
                    let moved = angles.moved_to(y.fixed_rows::<3>(0).into_owned());
                    plant.derivative_blended_at(y, d, &moved)
                };
                for k in 0..3 {
                    let mut y = *x;
                    y[k] += 1e-7 * x[k].abs().max(1.0);
                    let want = (f(&y) - fx).fixed_rows::<3>(3) / (y[k] - x[k]);
                    assert_eq!(got.column(k), want, "{name} column {k}");
                }
            }
        }
    }

    #[test]
    fn the_jacobian_is_the_derivative_of_the_acceleration() {
        let actuators = [JointActuator::default(); 3];
        check(
            &Plant::with_actuators(SpatialLeg::new(LegParams::si()), actuators),
            "spatial",
        );
        check(
            &Plant::with_actuators(PlanarLeg::new(LegParams::si()), actuators),
            "planar",
        );
    }

    #[test]
    fn there_is_none_without_drives_or_with_a_stick_slip_joint() {
        let x = SVector::<f64, 6>::zeros();
        let d = [(Vector3::zeros(), 1.0)];
        let angles = JointAngles::new(Vector3::zeros());
        let bare = Plant::rigid(SpatialLeg::new(LegParams::si()));
        assert!(bare.acceleration_jacobian(&x, &d, &x, &angles).is_none());
        let mut actuators = [JointActuator::default(); 3];
        actuators[1].friction.model = crate::FrictionModel::Stiction;
        let sticking = Plant::with_actuators(SpatialLeg::new(LegParams::si()), actuators);
        assert!(
            sticking
                .acceleration_jacobian(&x, &d, &x, &angles)
                .is_none()
        );
    }
}
