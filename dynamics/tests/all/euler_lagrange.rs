//! The closed-form models are Euler-Lagrange: L = T − V is built here from the kinematics alone
//! (centres of mass, link orientations, rod inertias), never from M, C or G, and
//! d/dt(∂L/∂q̇) − ∂L/∂q is taken numerically along a trajectory and compared with the model's
//! inverse dynamics.

use dynamics::nalgebra::Matrix3;
use dynamics::{LegModel, LegParams, PlanarLeg, SpatialLeg, Vector3};

/// Five-point central difference of a scalar function at 0: error O(h⁴).
fn d5(f: impl Fn(f64) -> f64, h: f64) -> f64 {
    (f(-2.0 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2.0 * h)) / (12.0 * h)
}

/// The vector of a skew-symmetric matrix (its symmetric part, pure rounding, is dropped).
fn vee(w: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        w[(2, 1)] - w[(1, 2)],
        w[(0, 2)] - w[(2, 0)],
        w[(1, 0)] - w[(0, 1)],
    )
}

/// T + (−V) evaluated from first principles: Σ ½·m·|v_c|² + ½·ωᵀ·(R·I·Rᵀ)·ω − Σ m·g·h.
fn lagrangian(
    model: &impl LegModel,
    up: &Vector3<f64>,
    q: &Vector3<f64>,
    qd: &Vector3<f64>,
) -> f64 {
    let p = model.params();
    let masses = p.masses_kg();
    let inertias = model.link_inertias();
    const H: f64 = 1e-3;
    let along = |s: f64| q + qd * s;
    let mut t = 0.0;
    for i in 0..3 {
        let v = Vector3::from_fn(|k, _| d5(|s| model.centres_of_mass(&along(s))[i].coords[k], H));
        let r = model.link_rotations(q)[i];
        let r_dot =
            Matrix3::from_fn(|a, b| d5(|s| model.link_rotations(&along(s))[i].matrix()[(a, b)], H));
        let omega = vee(&(r_dot * r.matrix().transpose()));
        let inertia_world = r.matrix() * inertias[i] * r.matrix().transpose();
        t += 0.5 * masses[i] * v.norm_squared() + 0.5 * omega.dot(&(inertia_world * omega));
    }
    let v: f64 = model
        .centres_of_mass(q)
        .iter()
        .zip(masses)
        .map(|(c, m)| m * p.gravity_m_s2 * c.coords.dot(up))
        .sum();
    t - v
}

/// A smooth trajectory q(t) = a + b·sin(ω·t + φ), with its derivatives.
struct Trajectory {
    a: Vector3<f64>,
    b: Vector3<f64>,
    w: Vector3<f64>,
    phase: Vector3<f64>,
}

impl Trajectory {
    fn q(&self, t: f64) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.a[i] + self.b[i] * (self.w[i] * t + self.phase[i]).sin())
    }
    fn qd(&self, t: f64) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.b[i] * self.w[i] * (self.w[i] * t + self.phase[i]).cos())
    }
    fn qdd(&self, t: f64) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            -self.b[i] * self.w[i].powi(2) * (self.w[i] * t + self.phase[i]).sin()
        })
    }
}

/// Largest |d/dt(∂L/∂q̇) − ∂L/∂q − τ_model| along the trajectory, N·m, and the largest |τ|.
fn worst_residual(model: &impl LegModel, up: Vector3<f64>, traj: &Trajectory) -> (f64, f64) {
    let momentum = |t: f64| {
        let (q, qd) = (traj.q(t), traj.qd(t));
        Vector3::from_fn(|k, _| {
            d5(
                |s| {
                    let mut v = qd;
                    v[k] += s;
                    lagrangian(model, &up, &q, &v)
                },
                1e-2,
            )
        })
    };
    let (mut worst, mut largest) = (0.0f64, 0.0f64);
    for step in 0..12 {
        let t = 0.137 * step as f64;
        let (q, qd) = (traj.q(t), traj.qd(t));
        let dp_dt = Vector3::from_fn(|k, _| d5(|s| momentum(t + s)[k], 1e-3));
        let dl_dq = Vector3::from_fn(|k, _| {
            d5(
                |s| {
                    let mut v = q;
                    v[k] += s;
                    lagrangian(model, &up, &v, &qd)
                },
                1e-3,
            )
        });
        let tau = model.inverse_dynamics(&q, &qd, &traj.qdd(t));
        worst = worst.max((dp_dt - dl_dq - tau).amax());
        largest = largest.max(tau.amax());
    }
    (worst, largest)
}

fn trajectory() -> Trajectory {
    Trajectory {
        a: Vector3::new(0.3, -0.8, 1.1),
        b: Vector3::new(0.9, 1.3, 0.7),
        w: Vector3::new(2.1, 3.3, 4.7),
        phase: Vector3::new(0.2, 1.0, -0.4),
    }
}

/// Nested five-point differences leave about 1e-9 N·m of truncation and rounding.
const TOLERANCE_NM: f64 = 1e-7;

#[test]
fn planar_model_is_euler_lagrange() {
    let (worst, largest) = worst_residual(
        &PlanarLeg::new(LegParams::si()),
        Vector3::y(),
        &trajectory(),
    );
    assert!(
        largest > 0.1,
        "the trajectory must load the joints ({largest} N·m)"
    );
    assert!(worst < TOLERANCE_NM, "residual {worst:e} N·m");
}

#[test]
fn spatial_model_is_euler_lagrange() {
    let (worst, largest) = worst_residual(
        &SpatialLeg::new(LegParams::si()),
        Vector3::z(),
        &trajectory(),
    );
    assert!(
        largest > 0.1,
        "the trajectory must load the joints ({largest} N·m)"
    );
    assert!(worst < TOLERANCE_NM, "residual {worst:e} N·m");
}

#[test]
fn a_wrong_model_is_caught() {
    // The check has teeth: a leg whose shank is 1 % heavier than the Lagrangian's fails it.
    let truth = PlanarLeg::new(LegParams::si());
    let wrong = PlanarLeg::new(LegParams {
        m3_kg: LegParams::si().m3_kg * 1.01,
        ..LegParams::si()
    });
    let traj = trajectory();
    let t = 0.5;
    let tau_truth = truth.inverse_dynamics(&traj.q(t), &traj.qd(t), &traj.qdd(t));
    let tau_wrong = wrong.inverse_dynamics(&traj.q(t), &traj.qd(t), &traj.qdd(t));
    assert!((tau_truth - tau_wrong).amax() > 100.0 * TOLERANCE_NM);
}
