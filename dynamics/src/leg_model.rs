//! The one trait over the planar and the spatial leg, so nothing downstream cares which.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::LegParams;

/// The terms of the equations of motion at one state:
///
/// ```text
/// M(q)·q̈ + C(q, q̇)·q̇ + G(q) = τ
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsTerms {
    /// Mass matrix M(q), kg·m².
    pub mass_matrix: Matrix3<f64>,
    /// Coriolis and centrifugal torques C(q, q̇)·q̇, N·m.
    pub coriolis_torque_nm: Vector3<f64>,
    /// Gravity torques G(q) = ∂V/∂q, N·m.
    pub gravity_torque_nm: Vector3<f64>,
}

/// A three-joint leg described by its Lagrangian L = T − V with T = ½·q̇ᵀ·M(q)·q̇.
///
/// Implementors give M(q) with its partial derivatives and the potential energy with its
/// gradient; the Coriolis matrix follows from the Christoffel symbols of the first kind,
///
/// ```text
/// C_ij = Σ_k Γ_ijk·q̇_k,   Γ_ijk = ½·(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i),
/// ```
///
/// which makes Ṁ − 2C skew-symmetric. Joint angles are relative (θ1, θ2, θ3), in radians.
pub trait LegModel {
    /// The leg's geometry, masses and gravity.
    fn params(&self) -> &LegParams;

    /// M(q) and its partial derivatives `[∂M/∂q1, ∂M/∂q2, ∂M/∂q3]`.
    fn mass_matrix_with_partials(&self, q_rad: &Vector3<f64>) -> (Matrix3<f64>, [Matrix3<f64>; 3]);

    /// M(q), kg·m².
    fn mass_matrix(&self, q_rad: &Vector3<f64>) -> Matrix3<f64> {
        self.mass_matrix_with_partials(q_rad).0
    }

    /// G(q) = ∂V/∂q, N·m.
    fn gravity_torque(&self, q_rad: &Vector3<f64>) -> Vector3<f64>;

    /// V(q) = Σ m_i·g·h_i with h_i the height of link i's centre of mass, J.
    fn potential_energy(&self, q_rad: &Vector3<f64>) -> f64;

    /// O1 (the first joint), O2, O3 and O4 (the foot) in the leg's base frame, m.
    fn link_ends(&self, q_rad: &Vector3<f64>) -> [Point3<f64>; 4];

    /// The centre of mass of each link in the leg's base frame, m.
    fn centres_of_mass(&self, q_rad: &Vector3<f64>) -> [Point3<f64>; 3] {
        let o = self.link_ends(q_rad);
        [0, 1, 2].map(|i| nalgebra::center(&o[i], &o[i + 1]))
    }

    /// The orientation of each link, `base_from_link`.
    fn link_rotations(&self, q_rad: &Vector3<f64>) -> [Rotation3<f64>; 3];

    /// Each link's inertia tensor about its centre of mass in its own frame, kg·m².
    fn link_inertias(&self) -> [Matrix3<f64>; 3];

    /// M, C·q̇ and G at one state, sharing the trigonometry.
    fn dynamics_terms(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> DynamicsTerms {
        let (mass_matrix, partials) = self.mass_matrix_with_partials(q_rad);
        DynamicsTerms {
            mass_matrix,
            coriolis_torque_nm: christoffel_torque(&partials, qd_rad_s),
            gravity_torque_nm: self.gravity_torque(q_rad),
        }
    }

    /// C(q, q̇) from the Christoffel symbols, N·m·s/rad.
    fn coriolis_matrix(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> Matrix3<f64> {
        let (_, dm) = self.mass_matrix_with_partials(q_rad);
        Matrix3::from_fn(|i, j| {
            (0..3)
                .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd_rad_s[k])
                .sum()
        })
    }

    /// Forward dynamics q̈ = M⁻¹·(τ − C·q̇ − G), rad/s².
    fn forward_dynamics(
        &self,
        q_rad: &Vector3<f64>,
        qd_rad_s: &Vector3<f64>,
        tau_nm: &Vector3<f64>,
    ) -> Vector3<f64> {
        self.forward_dynamics_with_armature(q_rad, qd_rad_s, tau_nm, &Vector3::zeros())
    }

    /// Forward dynamics with extra inertia on M's diagonal (the drives' reflected rotor inertia
    /// N²·J_m): q̈ = (M + diag(armature))⁻¹·(τ − C·q̇ − G), rad/s².
    fn forward_dynamics_with_armature(
        &self,
        q_rad: &Vector3<f64>,
        qd_rad_s: &Vector3<f64>,
        tau_nm: &Vector3<f64>,
        armature_kg_m2: &Vector3<f64>,
    ) -> Vector3<f64> {
        let terms = self.dynamics_terms(q_rad, qd_rad_s);
        let m = terms.mass_matrix + Matrix3::from_diagonal(armature_kg_m2);
        let rhs = tau_nm - terms.coriolis_torque_nm - terms.gravity_torque_nm;
        solve_spd(&m, &rhs)
    }

    /// Inverse dynamics τ = M·q̈ + C·q̇ + G, N·m.
    fn inverse_dynamics(
        &self,
        q_rad: &Vector3<f64>,
        qd_rad_s: &Vector3<f64>,
        qdd_rad_s2: &Vector3<f64>,
    ) -> Vector3<f64> {
        let terms = self.dynamics_terms(q_rad, qd_rad_s);
        terms.mass_matrix * qdd_rad_s2 + terms.coriolis_torque_nm + terms.gravity_torque_nm
    }

    /// T = ½·q̇ᵀ·M(q)·q̇, J.
    fn kinetic_energy(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> f64 {
        0.5 * qd_rad_s.dot(&(self.mass_matrix(q_rad) * qd_rad_s))
    }

    /// T + V, J.
    fn total_energy(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> f64 {
        self.kinetic_energy(q_rad, qd_rad_s) + self.potential_energy(q_rad)
    }
}

/// C(q, q̇)·q̇ from the partials of M, without forming C:
/// `(C·q̇)_i = (Ṁ·q̇)_i − ½·q̇ᵀ·(∂M/∂q_i)·q̇` with `Ṁ = Σ_k ∂M/∂q_k·q̇_k`.
pub(crate) fn christoffel_torque(dm: &[Matrix3<f64>; 3], qd: &Vector3<f64>) -> Vector3<f64> {
    let m_dot = dm[0] * qd[0] + dm[1] * qd[1] + dm[2] * qd[2];
    let half_quadratic = Vector3::from_fn(|i, _| 0.5 * qd.dot(&(dm[i] * qd)));
    m_dot * qd - half_quadratic
}

/// Solves M·x = b for a symmetric positive definite 3×3 M by an unrolled Cholesky
/// factorisation (M is SPD for every physical leg, so no pivoting is needed).
pub(crate) fn solve_spd(m: &Matrix3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let l11 = m[(0, 0)].sqrt();
    let l21 = m[(1, 0)] / l11;
    let l31 = m[(2, 0)] / l11;
    let l22 = (m[(1, 1)] - l21 * l21).sqrt();
    let l32 = (m[(2, 1)] - l31 * l21) / l22;
    let l33 = (m[(2, 2)] - l31 * l31 - l32 * l32).sqrt();
    let y1 = b[0] / l11;
    let y2 = (b[1] - l21 * y1) / l22;
    let y3 = (b[2] - l31 * y1 - l32 * y2) / l33;
    let x3 = y3 / l33;
    let x2 = (y2 - l32 * x3) / l22;
    let x1 = (y1 - l21 * x2 - l31 * x3) / l11;
    Vector3::new(x1, x2, x3)
}
