//! Where the planar and spatial models coincide they must agree: with the side-swing joint at
//! rest at q1 = 0, the spatial thigh and shank swing in the x-z plane exactly like the planar
//! links 2 and 3 with link 1 held.
//!
//! Mapping: the spatial thigh points along (−sin q2, −cos q2) in (x, z); the planar one along
//! (cos φ2, sin φ2) in (x, y). So φ2 = θ1 + θ2 = −q2 − π/2 and θ3 = −q3: the rotation sense is
//! opposite (a rotation about +y turns z into x), so velocities, accelerations and torques change sign.

use std::f64::consts::FRAC_PI_2;

use dynamics::{LegModel, LegParams, PlanarLeg, SpatialLeg, Vector3};

use crate::Rng;

#[test]
fn hip_and_knee_dynamics_agree() {
    let planar = PlanarLeg::new(LegParams::si());
    let spatial = SpatialLeg::new(LegParams::si());
    let mut rng = Rng::new(23);
    for _ in 0..500 {
        let theta1 = rng.uniform(-3.0, 3.0);
        let (q2, q3) = (rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        let (qd2, qd3) = (rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
        let (qdd2, qdd3) = (rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0));

        let tau_s = spatial.inverse_dynamics(
            &Vector3::new(0.0, q2, q3),
            &Vector3::new(0.0, qd2, qd3),
            &Vector3::new(0.0, qdd2, qdd3),
        );
        let q_p = Vector3::new(theta1, -q2 - FRAC_PI_2 - theta1, -q3);
        let tau_p = planar.inverse_dynamics(
            &q_p,
            &Vector3::new(0.0, -qd2, -qd3),
            &Vector3::new(0.0, -qdd2, -qdd3),
        );
        approx::assert_relative_eq!(tau_s[1], -tau_p[1], epsilon = 1e-12);
        approx::assert_relative_eq!(tau_s[2], -tau_p[2], epsilon = 1e-12);

        let m_s = spatial.mass_matrix(&Vector3::new(0.0, q2, q3));
        let m_p = planar.mass_matrix(&q_p);
        approx::assert_relative_eq!(
            m_s.fixed_view::<2, 2>(1, 1).into_owned(),
            m_p.fixed_view::<2, 2>(1, 1).into_owned(),
            epsilon = 1e-15
        );

        // The shank's end relative to the hip: (x, z) spatial ↔ (x, y) planar.
        let o_s = spatial.link_ends(&Vector3::new(0.0, q2, q3));
        let o_p = planar.link_ends(&q_p);
        let (ds, dp) = (o_s[3] - o_s[1], o_p[3] - o_p[1]);
        approx::assert_relative_eq!(ds.x, dp.x, epsilon = 1e-15);
        approx::assert_relative_eq!(ds.z, dp.y, epsilon = 1e-15);
    }
}
