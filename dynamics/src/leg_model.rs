//! The one trait over the planar and the spatial leg, so nothing downstream cares which.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::{JointAngles, LegParams};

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
///
/// M never depends on q1: turning the whole chain about its first, base-fixed axis is a rigid
/// motion, which leaves the kinetic energy unchanged. So only ∂M/∂q2 and ∂M/∂q3 are asked for.
pub trait LegModel {
    /// The leg's geometry, masses and gravity.
    fn params(&self) -> &LegParams;

    /// M(q) and its partial derivatives `[∂M/∂q2, ∂M/∂q3]` (∂M/∂q1 is zero).
    fn mass_matrix_with_partials(&self, q_rad: &Vector3<f64>) -> (Matrix3<f64>, [Matrix3<f64>; 2]);

    /// [`LegModel::mass_matrix_with_partials`] at `angles.q_rad`, the sines and cosines taken
    /// from `angles` (those of [`JointAngles::new`] give the same matrices to the bit).
    fn mass_matrix_with_partials_at(
        &self,
        angles: &JointAngles,
    ) -> (Matrix3<f64>, [Matrix3<f64>; 2]) {
        self.mass_matrix_with_partials(&angles.q_rad)
    }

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

    /// [`LegModel::link_ends`] at `angles.q_rad`, the sines and cosines taken from `angles`
    /// (those of [`JointAngles::new`] give the same points to the bit).
    fn link_ends_at(&self, angles: &JointAngles) -> [Point3<f64>; 4] {
        self.link_ends(&angles.q_rad)
    }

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

    /// [`LegModel::dynamics_terms`] at `angles.q_rad`, with the angles' sines and cosines
    /// taken from `angles` (those of [`JointAngles::new`] give the same terms to the bit).
    fn dynamics_terms_at(&self, angles: &JointAngles, qd_rad_s: &Vector3<f64>) -> DynamicsTerms {
        self.dynamics_terms(&angles.q_rad, qd_rad_s)
    }

    /// C(q, q̇) from the Christoffel symbols, N·m·s/rad.
    fn coriolis_matrix(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> Matrix3<f64> {
        let (_, [dm2, dm3]) = self.mass_matrix_with_partials(q_rad);
        let dm = [Matrix3::zeros(), dm2, dm3];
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
        let terms = self.dynamics_terms(q_rad, qd_rad_s);
        let rhs = tau_nm - terms.coriolis_torque_nm - terms.gravity_torque_nm;
        solve_spd(&terms.mass_matrix, &rhs)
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
/// `(C·q̇)_i = (Ṁ·q̇)_i − ½·q̇ᵀ·(∂M/∂q_i)·q̇` with `Ṁ = ∂M/∂q2·q̇2 + ∂M/∂q3·q̇3`.
fn christoffel_torque(dm: &[Matrix3<f64>; 2], qd: &Vector3<f64>) -> Vector3<f64> {
    let m_dot = dm[0] * qd[1] + dm[1] * qd[2];
    let m_dot_qd = m_dot * qd;
    Vector3::new(
        m_dot_qd[0],
        m_dot_qd[1] - 0.5 * qd.dot(&(dm[0] * qd)),
        m_dot_qd[2] - 0.5 * qd.dot(&(dm[1] * qd)),
    )
}

/// Solves M·x = b for a symmetric positive definite 3×3 M by its adjugate (Cramer's rule):
/// one division and independent products, where a Cholesky factorisation would chain three
/// square roots and six divisions. M is well conditioned for every physical leg (its condition
/// number stays below 1e3), so the adjugate loses nothing measurable.
pub(crate) fn solve_spd(m: &Matrix3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    let (a11, a12, a13) = (m[(0, 0)], m[(0, 1)], m[(0, 2)]);
    let (a22, a23, a33) = (m[(1, 1)], m[(1, 2)], m[(2, 2)]);
    // Cofactors of a symmetric matrix: the adjugate is symmetric too.
    let c11 = a22 * a33 - a23 * a23;
    let c12 = a13 * a23 - a12 * a33;
    let c13 = a12 * a23 - a13 * a22;
    let c22 = a11 * a33 - a13 * a13;
    let c23 = a12 * a13 - a11 * a23;
    let c33 = a11 * a22 - a12 * a12;
    let inv_det = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13);
    Vector3::new(
        (c11 * b[0] + c12 * b[1] + c13 * b[2]) * inv_det,
        (c12 * b[0] + c22 * b[1] + c23 * b[2]) * inv_det,
        (c13 * b[0] + c23 * b[1] + c33 * b[2]) * inv_det,
    )
}

/// The inverse of a symmetric positive definite 3×3 M by its adjugate, as [`solve_spd`].
pub(crate) fn inverse_spd(m: &Matrix3<f64>) -> Matrix3<f64> {
    let (a11, a12, a13) = (m[(0, 0)], m[(0, 1)], m[(0, 2)]);
    let (a22, a23, a33) = (m[(1, 1)], m[(1, 2)], m[(2, 2)]);
    let c11 = a22 * a33 - a23 * a23;
    let c12 = a13 * a23 - a12 * a33;
    let c13 = a12 * a23 - a13 * a22;
    let c22 = a11 * a33 - a13 * a13;
    let c23 = a12 * a13 - a11 * a23;
    let c33 = a11 * a22 - a12 * a12;
    let inv_det = 1.0 / (a11 * c11 + a12 * c12 + a13 * c13);
    Matrix3::new(c11, c12, c13, c12, c22, c23, c13, c23, c33) * inv_det
}
