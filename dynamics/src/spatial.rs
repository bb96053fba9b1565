//! The real geometry of a Mini-Bot leg: side-swing hip about the body's x axis, hip and knee
//! about the axis normal to the leg plane.

use nalgebra::{Matrix3, Point3, Rotation3, Vector3};

use crate::{DynamicsTerms, JointAngles, LegModel, LegParams};

/// The spatial model of one leg, in the convention of `docs/reference/minibot_leg_spatial.urdf`.
///
/// Body frame: x forward, y left, z up, gravity −z. Joint 1 (side-swing hip) turns about x at
/// the origin; link d runs along +y from it to the hip joint O2; joints 2 (hip) and 3 (knee)
/// turn about the abduction frame's y axis; thigh and shank point along −z at q = 0, so q = 0
/// is the leg hanging straight down. Rods as in the planar model (m·L²/12 across the rod).
///
/// In the abduction frame (rotated by q1 about x) the thigh and shank move in the plane y' = d.
/// With (x'_i, z'_i) a centre of mass in that plane and ψ_i its link's angle about y',
/// ```text
/// T_i = ½·m_i·(ẋ'² + ż'² + q̇1²·(d² + z'²) + 2·d·q̇1·ż') + ½·I_i·(cos²ψ_i·q̇1² + ψ̇_i²)
/// V   = g·(m1·d/2 + (m2 + m3)·d)·sin q1 + g·cos q1·(m2·z'_2 + m3·z'_3)
/// ```
/// which gives the closed-form M(q) below; see `docs/model.md`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialLeg {
    /// Geometry, masses and gravity.
    pub params: LegParams,
}

struct Trig {
    s1: f64,
    c1: f64,
    s2: f64,
    c2: f64,
    s3: f64,
    c3: f64,
    s23: f64,
    c23: f64,
}

impl Trig {
    fn new(q: &Vector3<f64>) -> Self {
        Self::of(&JointAngles::new(*q))
    }

    fn of(angles: &JointAngles) -> Self {
        let [s1, s2, s3] = angles.sin.into();
        let [c1, c2, c3] = angles.cos.into();
        Self {
            s1,
            c1,
            s2,
            c2,
            s3,
            c3,
            s23: s2 * c3 + c2 * s3,
            c23: c2 * c3 - s2 * s3,
        }
    }
}

/// Heights (z') of the thigh's and shank's centres of mass in the abduction frame, relative to
/// the hip, and their partials: `z2, ∂z2/∂q2, z3, ∂z3/∂q2, ∂z3/∂q3`.
/// The non-zero entries of ∂M/∂q2 (m11, m12, m13) and ∂M/∂q3 (m11, m12, m13, m22, m23);
/// ∂M13/∂q2 = ∂M13/∂q3.
struct MassPartials {
    m11_q2: f64,
    m11_q3: f64,
    m12_q2: f64,
    m12_q3: f64,
    m13_q: f64,
    m22_q3: f64,
    m23_q3: f64,
}

impl MassPartials {
    fn matrices(&self) -> [Matrix3<f64>; 2] {
        let p = self;
        [
            Matrix3::new(
                p.m11_q2, p.m12_q2, p.m13_q, //
                p.m12_q2, 0.0, 0.0, //
                p.m13_q, 0.0, 0.0,
            ),
            Matrix3::new(
                p.m11_q3, p.m12_q3, p.m13_q, //
                p.m12_q3, p.m22_q3, p.m23_q3, //
                p.m13_q, p.m23_q3, 0.0,
            ),
        ]
    }

    /// C·q̇ = Ṁ·q̇ − ½·(0, q̇ᵀ·∂M/∂q2·q̇, q̇ᵀ·∂M/∂q3·q̇), written out over the non-zero entries
    /// (the same Christoffel form as [`crate::LegModel::coriolis_matrix`]; the tests compare them).
    fn coriolis_torque(&self, qd: &Vector3<f64>) -> Vector3<f64> {
        let p = self;
        let (w1, w2, w3) = (qd[0], qd[1], qd[2]);
        let md11 = p.m11_q2 * w2 + p.m11_q3 * w3;
        let md12 = p.m12_q2 * w2 + p.m12_q3 * w3;
        let md13 = p.m13_q * (w2 + w3);
        let md22 = p.m22_q3 * w3;
        let md23 = p.m23_q3 * w3;
        let quad2 = p.m11_q2 * w1 * w1 + 2.0 * w1 * (p.m12_q2 * w2 + p.m13_q * w3);
        let quad3 = p.m11_q3 * w1 * w1
            + 2.0 * w1 * (p.m12_q3 * w2 + p.m13_q * w3)
            + w2 * (p.m22_q3 * w2 + 2.0 * p.m23_q3 * w3);
        Vector3::new(
            md11 * w1 + md12 * w2 + md13 * w3,
            md12 * w1 + md22 * w2 + md23 * w3 - 0.5 * quad2,
            md13 * w1 + md23 * w2 - 0.5 * quad3,
        )
    }
}

struct Heights {
    z2: f64,
    z2_q2: f64,
    z3: f64,
    z3_q2: f64,
    z3_q3: f64,
}

impl SpatialLeg {
    /// The spatial leg with the given parameters.
    pub fn new(params: LegParams) -> Self {
        Self { params }
    }

    fn heights(&self, t: &Trig) -> Heights {
        let p = &self.params;
        Heights {
            z2: -0.5 * p.l2_m * t.c2,
            z2_q2: 0.5 * p.l2_m * t.s2,
            z3: -p.l2_m * t.c2 - 0.5 * p.l3_m * t.c23,
            z3_q2: p.l2_m * t.s2 + 0.5 * p.l3_m * t.s23,
            z3_q3: 0.5 * p.l3_m * t.s23,
        }
    }

    fn mass_terms(&self, t: &Trig) -> (Matrix3<f64>, MassPartials) {
        let p = &self.params;
        let (d, l2, l3) = (p.d_m, p.l2_m, p.l3_m);
        let (m1, m2, m3) = (p.m1_kg, p.m2_kg, p.m3_kg);
        let [_, i2, i3] = p.rod_inertias_kg_m2();
        let h = self.heights(t);

        let m11 = m1 * d * d / 3.0
            + (m2 + m3) * d * d
            + m2 * h.z2 * h.z2
            + m3 * h.z3 * h.z3
            + i2 * t.c2 * t.c2
            + i3 * t.c23 * t.c23;
        let m12 = d * (m2 * h.z2_q2 + m3 * h.z3_q2);
        let m13 = d * m3 * h.z3_q3;
        let m22 = i2 + i3 + m2 * l2 * l2 / 4.0 + m3 * (l2 * l2 + l3 * l3 / 4.0 + l2 * l3 * t.c3);
        let m23 = i3 + m3 * (l3 * l3 / 4.0 + 0.5 * l2 * l3 * t.c3);
        let m33 = i3 + m3 * l3 * l3 / 4.0;
        let mass = Matrix3::new(m11, m12, m13, m12, m22, m23, m13, m23, m33);

        // Second partials of the heights: ∂z2_q2/∂q2 = −z2 etc. (they are cosines).
        let z2_q2q2 = 0.5 * l2 * t.c2;
        let z3_q2q2 = l2 * t.c2 + 0.5 * l3 * t.c23;
        let z3_q3q = 0.5 * l3 * t.c23; // ∂(∂z3/∂q3)/∂q2 = ∂(∂z3/∂q3)/∂q3 = ∂(∂z3/∂q2)/∂q3

        let partials = MassPartials {
            m11_q2: 2.0 * (m2 * h.z2 * h.z2_q2 + m3 * h.z3 * h.z3_q2)
                - 2.0 * (i2 * t.c2 * t.s2 + i3 * t.c23 * t.s23),
            m11_q3: 2.0 * m3 * h.z3 * h.z3_q3 - 2.0 * i3 * t.c23 * t.s23,
            m12_q2: d * (m2 * z2_q2q2 + m3 * z3_q2q2),
            m12_q3: d * m3 * z3_q3q,
            m13_q: d * m3 * z3_q3q,
            m22_q3: -m3 * l2 * l3 * t.s3,
            m23_q3: -0.5 * m3 * l2 * l3 * t.s3,
        };
        (mass, partials)
    }

    fn gravity_terms(&self, t: &Trig) -> Vector3<f64> {
        let p = &self.params;
        let g = p.gravity_m_s2;
        let h = self.heights(t);
        let lateral = (0.5 * p.m1_kg + p.m2_kg + p.m3_kg) * p.d_m;
        let vertical = p.m2_kg * h.z2 + p.m3_kg * h.z3;
        Vector3::new(
            g * (lateral * t.c1 - vertical * t.s1),
            g * t.c1 * (p.m2_kg * h.z2_q2 + p.m3_kg * h.z3_q2),
            g * t.c1 * p.m3_kg * h.z3_q3,
        )
    }
}

impl LegModel for SpatialLeg {
    fn params(&self) -> &LegParams {
        &self.params
    }

    fn mass_matrix_with_partials(&self, q_rad: &Vector3<f64>) -> (Matrix3<f64>, [Matrix3<f64>; 2]) {
        self.mass_matrix_with_partials_at(&JointAngles::new(*q_rad))
    }

    fn mass_matrix_with_partials_at(
        &self,
        angles: &JointAngles,
    ) -> (Matrix3<f64>, [Matrix3<f64>; 2]) {
        let (m, partials) = self.mass_terms(&Trig::of(angles));
        (m, partials.matrices())
    }

    fn mass_matrix(&self, q_rad: &Vector3<f64>) -> Matrix3<f64> {
        self.mass_terms(&Trig::new(q_rad)).0
    }

    fn gravity_torque(&self, q_rad: &Vector3<f64>) -> Vector3<f64> {
        self.gravity_terms(&Trig::new(q_rad))
    }

    fn potential_energy(&self, q_rad: &Vector3<f64>) -> f64 {
        let t = Trig::new(q_rad);
        let p = &self.params;
        let h = self.heights(&t);
        let lateral = (0.5 * p.m1_kg + p.m2_kg + p.m3_kg) * p.d_m;
        p.gravity_m_s2 * (lateral * t.s1 + t.c1 * (p.m2_kg * h.z2 + p.m3_kg * h.z3))
    }

    fn link_ends(&self, q_rad: &Vector3<f64>) -> [Point3<f64>; 4] {
        self.link_ends_at(&JointAngles::new(*q_rad))
    }

    fn link_ends_at(&self, angles: &JointAngles) -> [Point3<f64>; 4] {
        let t = Trig::of(angles);
        let p = &self.params;
        let in_abduction_frame = [
            Vector3::zeros(),
            Vector3::new(0.0, p.d_m, 0.0),
            Vector3::new(-p.l2_m * t.s2, p.d_m, -p.l2_m * t.c2),
            Vector3::new(
                -p.l2_m * t.s2 - p.l3_m * t.s23,
                p.d_m,
                -p.l2_m * t.c2 - p.l3_m * t.c23,
            ),
        ];
        // base_from_abduction = R_x(q1).
        in_abduction_frame
            .map(|v| Point3::new(v.x, t.c1 * v.y - t.s1 * v.z, t.s1 * v.y + t.c1 * v.z))
    }

    fn link_rotations(&self, q_rad: &Vector3<f64>) -> [Rotation3<f64>; 3] {
        let abduction = Rotation3::from_axis_angle(&Vector3::x_axis(), q_rad[0]);
        let pitch = |a: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), a);
        [
            abduction,
            abduction * pitch(q_rad[1]),
            abduction * pitch(q_rad[1] + q_rad[2]),
        ]
    }

    /// Link d is a rod along y, thigh and shank rods along −z (the URDF's inertials).
    fn link_inertias(&self) -> [Matrix3<f64>; 3] {
        let [i1, i2, i3] = self.params.rod_inertias_kg_m2();
        [
            Matrix3::from_diagonal(&Vector3::new(i1, 0.0, i1)),
            Matrix3::from_diagonal(&Vector3::new(i2, i2, 0.0)),
            Matrix3::from_diagonal(&Vector3::new(i3, i3, 0.0)),
        ]
    }

    fn dynamics_terms(&self, q_rad: &Vector3<f64>, qd_rad_s: &Vector3<f64>) -> DynamicsTerms {
        self.dynamics_terms_at(&JointAngles::new(*q_rad), qd_rad_s)
    }

    fn dynamics_terms_at(&self, angles: &JointAngles, qd_rad_s: &Vector3<f64>) -> DynamicsTerms {
        let t = Trig::of(angles);
        let (mass_matrix, partials) = self.mass_terms(&t);
        DynamicsTerms {
            mass_matrix,
            coriolis_torque_nm: partials.coriolis_torque(qd_rad_s),
            gravity_torque_nm: self.gravity_terms(&t),
        }
    }
}
