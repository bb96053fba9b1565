//! The paper's planar leg (Table II): three rods in one vertical plane, every joint normal to it.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::{DynamicsTerms, JointAngles, LegModel, LegParams};

/// The paper's planar model of one leg.
///
/// Angles are relative (θ1, θ2, θ3); the absolute link angles, measured from the horizontal x
/// axis towards the vertical y axis (gravity along −y), are φ1 = θ1, φ2 = θ1 + θ2,
/// φ3 = θ1 + θ2 + θ3. Centres of mass sit at mid-link, each rod has inertia m·L²/12 about its
/// centre and rotational energy ½·I·φ̇² with the absolute angular velocity. In absolute
/// coordinates the mass matrix is `A_ab = h_ab·cos(φ_a − φ_b)` and with φ = S·θ
/// (S lower-triangular ones) the model's is `M(θ) = Sᵀ·A·S`; see `docs/model.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarLeg {
    /// Geometry, masses and gravity.
    pub params: LegParams,
    h: Coefficients,
}

/// Constant coefficients of the planar Lagrangian, precomputed from the parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coefficients {
    /// Diagonal of A: h11, h22, h33.
    diag: [f64; 3],
    /// h12, h13, h23.
    h12: f64,
    h13: f64,
    h23: f64,
    /// m·g·(lever) of each absolute angle in V = Σ k_a·sin φ_a.
    gravity: [f64; 3],
}

/// sin/cos of the relative and absolute angles at one configuration.
struct Trig {
    s2: f64,
    c2: f64,
    s3: f64,
    c3: f64,
    s23: f64,
    c23: f64,
    /// cos φ1, cos φ2, cos φ3.
    c_abs: [f64; 3],
    s_abs: [f64; 3],
}

impl Trig {
    fn new(q: &Vector3<f64>) -> Self {
        Self::of(&JointAngles::new(*q))
    }

    fn of(angles: &JointAngles) -> Self {
        let [s1, s2, s3] = angles.sin.into();
        let [c1, c2, c3] = angles.cos.into();
        // Angle sums by the addition theorems: three sin_cos calls instead of six.
        let s23 = s2 * c3 + c2 * s3;
        let c23 = c2 * c3 - s2 * s3;
        let s12 = s1 * c2 + c1 * s2;
        let c12 = c1 * c2 - s1 * s2;
        let s123 = s12 * c3 + c12 * s3;
        let c123 = c12 * c3 - s12 * s3;
        Self {
            s2,
            c2,
            s3,
            c3,
            s23,
            c23,
            c_abs: [c1, c12, c123],
            s_abs: [s1, s12, s123],
        }
    }
}

impl PlanarLeg {
    /// The planar leg with the given parameters.
    pub fn new(params: LegParams) -> Self {
        let [d, l2, l3] = params.lengths_m();
        let [m1, m2, m3] = params.masses_kg();
        let g = params.gravity_m_s2;
        let h = Coefficients {
            // m·L²/4 (centre) + m·L²/12 (rod) = m·L²/3, plus the links beyond carried at the end.
            diag: [
                m1 * d * d / 3.0 + (m2 + m3) * d * d,
                m2 * l2 * l2 / 3.0 + m3 * l2 * l2,
                m3 * l3 * l3 / 3.0,
            ],
            h12: (0.5 * m2 + m3) * d * l2,
            h13: 0.5 * m3 * d * l3,
            h23: 0.5 * m3 * l2 * l3,
            gravity: [
                g * (0.5 * m1 + m2 + m3) * d,
                g * (0.5 * m2 + m3) * l2,
                g * 0.5 * m3 * l3,
            ],
        };
        Self { params, h }
    }

    /// M = Sᵀ·A·S written out: `M_ij = Σ_{a ≥ i} Σ_{b ≥ j} A_ab` with
    /// A_12 = h12·cos θ2, A_13 = h13·cos(θ2 + θ3), A_23 = h23·cos θ3.
    fn mass_matrix_closed(&self, t: &Trig) -> Matrix3<f64> {
        let h = &self.h;
        let [h11, h22, h33] = h.diag;
        let (a12, a13, a23) = (h.h12 * t.c2, h.h13 * t.c23, h.h23 * t.c3);
        let m33 = h33;
        let m23 = a23 + h33;
        let m22 = h22 + h33 + 2.0 * a23;
        let m13 = a13 + m23;
        let m12 = a12 + a13 + m22;
        let m11 = h11 + m22 + 2.0 * (a12 + a13);
        Matrix3::new(m11, m12, m13, m12, m22, m23, m13, m23, m33)
    }

    /// M and its partials from the absolute-coordinate matrix A and its partials.
    fn mass_terms(&self, t: &Trig) -> (Matrix3<f64>, [Matrix3<f64>; 2]) {
        let h = &self.h;
        // A depends on θ2 through cos θ2 and cos(θ2 + θ3), on θ3 through cos θ3 and cos(θ2 + θ3).
        let da_dq2 = symmetric([0.0; 3], -h.h12 * t.s2, -h.h13 * t.s23, 0.0);
        let da_dq3 = symmetric([0.0; 3], 0.0, -h.h13 * t.s23, -h.h23 * t.s3);
        (
            self.mass_matrix_closed(t),
            [congruence(&da_dq2), congruence(&da_dq3)],
        )
    }

    /// C·q̇ in absolute coordinates, `b_a = Σ_b h_ab·sin(φ_a − φ_b)·φ̇_b²`, mapped back by Sᵀ
    /// (the same vector as the Christoffel form; the tests check one against the other).
    fn coriolis_closed(&self, t: &Trig, qd: &Vector3<f64>) -> Vector3<f64> {
        let h = &self.h;
        let w1 = qd[0];
        let w2 = w1 + qd[1];
        let w3 = w2 + qd[2];
        let (w1s, w2s, w3s) = (w1 * w1, w2 * w2, w3 * w3);
        // sin(φ1 − φ2) = −sin θ2, sin(φ2 − φ3) = −sin θ3, sin(φ1 − φ3) = −sin(θ2 + θ3).
        let (k12, k13, k23) = (h.h12 * t.s2, h.h13 * t.s23, h.h23 * t.s3);
        let b1 = -k12 * w2s - k13 * w3s;
        let b2 = k12 * w1s - k23 * w3s;
        let b3 = k13 * w1s + k23 * w2s;
        Vector3::new(b1 + b2 + b3, b2 + b3, b3)
    }

    fn gravity_terms(&self, t: &Trig) -> Vector3<f64> {
        let k = &self.h.gravity;
        // ∂V/∂φ_a = k_a·cos φ_a; ∂V/∂θ_i = Σ_{a ≥ i} ∂V/∂φ_a.
        let g3 = k[2] * t.c_abs[2];
        let g2 = k[1] * t.c_abs[1] + g3;
        let g1 = k[0] * t.c_abs[0] + g2;
        Vector3::new(g1, g2, g3)
    }
}

/// A symmetric matrix from its diagonal and its upper entries (12, 13, 23).
fn symmetric(diag: [f64; 3], a12: f64, a13: f64, a23: f64) -> Matrix3<f64> {
    Matrix3::new(
        diag[0], a12, a13, //
        a12, diag[1], a23, //
        a13, a23, diag[2],
    )
}

/// Sᵀ·A·S with S the lower-triangular matrix of ones: `(SᵀAS)_ij = Σ_{a ≥ i} Σ_{b ≥ j} A_ab`.
fn congruence(a: &Matrix3<f64>) -> Matrix3<f64> {
    // Suffix sums over rows, then over columns.
    let mut r = *a;
    for j in 0..3 {
        r[(1, j)] += r[(2, j)];
        r[(0, j)] += r[(1, j)];
    }
    for i in 0..3 {
        r[(i, 1)] += r[(i, 2)];
        r[(i, 0)] += r[(i, 1)];
    }
    // The two triangles summed in different orders: mirror one so M is exactly symmetric.
    r.fill_lower_triangle_with_upper_triangle();
    r
}

impl LegModel for PlanarLeg {
    fn params(&self) -> &LegParams {
        &self.params
    }

    fn mass_matrix_with_partials(&self, q_rad: &Vector3<f64>) -> (Matrix3<f64>, [Matrix3<f64>; 2]) {
        self.mass_terms(&Trig::new(q_rad))
    }

    fn mass_matrix_with_partials_at(
        &self,
        angles: &JointAngles,
    ) -> (Matrix3<f64>, [Matrix3<f64>; 2]) {
        self.mass_terms(&Trig::of(angles))
    }

    fn gravity_torque(&self, q_rad: &Vector3<f64>) -> Vector3<f64> {
        self.gravity_terms(&Trig::new(q_rad))
    }

    fn potential_energy(&self, q_rad: &Vector3<f64>) -> f64 {
        let t = Trig::new(q_rad);
        let k = &self.h.gravity;
        k[0] * t.s_abs[0] + k[1] * t.s_abs[1] + k[2] * t.s_abs[2]
    }

    fn link_ends(&self, q_rad: &Vector3<f64>) -> [Point3<f64>; 4] {
        self.link_ends_at(&JointAngles::new(*q_rad))
    }

    fn link_ends_at(&self, angles: &JointAngles) -> [Point3<f64>; 4] {
        let t = Trig::of(angles);
        let lengths = self.params.lengths_m();
        let mut ends = [Point3::origin(); 4];
        for i in 0..3 {
            ends[i + 1] = ends[i] + Vector3::new(t.c_abs[i], t.s_abs[i], 0.0) * lengths[i];
        }
        ends
    }

    fn link_rotations(&self, q_rad: &Vector3<f64>) -> [Rotation3<f64>; 3] {
        let phi = [
            q_rad[0],
            q_rad[0] + q_rad[1],
            q_rad[0] + q_rad[1] + q_rad[2],
        ];
        phi.map(|p| Rotation3::from_axis_angle(&Vector3::z_axis(), p))
    }

    /// Rods along their link's x axis: no inertia about the rod, m·L²/12 across it.
    fn link_inertias(&self) -> [Matrix3<f64>; 3] {
        self.params
            .rod_inertias_kg_m2()
            .map(|i| Matrix3::from_diagonal(&Vector3::new(0.0, i, i)))
    }

    fn mass_matrix(&self, q_rad: &Vector3<f64>) -> Matrix3<f64> {
        self.mass_matrix_closed(&Trig::new(q_rad))
    }

    fn dynamics_terms(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> DynamicsTerms {
        self.dynamics_terms_at(&JointAngles::new(*q_rad), qd_rad_s)
    }

    fn dynamics_terms_at(&self, angles: &JointAngles, qd_rad_s: &Vector3<f64>) -> DynamicsTerms {
        let t = Trig::of(angles);
        DynamicsTerms {
            mass_matrix: self.mass_matrix_closed(&t),
            coriolis_torque_nm: self.coriolis_closed(&t, qd_rad_s),
            gravity_torque_nm: self.gravity_terms(&t),
        }
    }
}
