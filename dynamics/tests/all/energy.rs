//! With zero torque and no drives the leg's energy is conserved; the adaptive integrator must
//! keep it to 1e-9 relative over 5 s.

use dynamics::{
    Command, CommandSchedule, Dopri5Options, Integrator, LegModel, LegParams, LegState, PlanarLeg,
    Plant, Simulation, SpatialLeg, Vector3,
};

/// Largest |E(t) − E(0)| over 0..5 s, relative to the energy that changes form (the largest
/// kinetic energy reached): E(0) itself is about 0 in the paper's case, so it cannot be the scale.
fn relative_drift<M: LegModel + Clone>(model: M, q0: Vector3<f64>, rtol: f64) -> f64 {
    let sim = Simulation {
        plant: Plant::rigid(model.clone()),
        initial: LegState::new(q0, Vector3::zeros()),
        start_secs: 0.0,
        commands: CommandSchedule::Constant(Command::Torque(Vector3::zeros())),
        integrator: Integrator::Dopri5(Dopri5Options::with_rtol(rtol)),
    };
    let times: Vec<f64> = (0..=500).map(|i| i as f64 * 0.01).collect();
    let traj = sim.run(&times).unwrap();
    let e0 = model.total_energy(&q0, &Vector3::zeros());
    let (mut drift, mut scale) = (0.0f64, 0.0f64);
    for s in &traj.states {
        drift = drift.max((model.total_energy(&s.q_rad, &s.qd_rad_s) - e0).abs());
        scale = scale.max(model.kinetic_energy(&s.q_rad, &s.qd_rad_s));
    }
    assert!(scale > 1e-3, "the leg must move");
    drift / scale
}

#[test]
fn paper_case_conserves_energy() {
    let drift = relative_drift(
        PlanarLeg::new(LegParams::paper()),
        Vector3::new(0.0, -std::f64::consts::PI, 0.0),
        1e-11,
    );
    assert!(drift <= 1e-9, "relative energy drift {drift:e}");
}

#[test]
fn physical_planar_and_spatial_legs_conserve_energy() {
    let q0 = Vector3::new(0.4, -1.2, 0.9);
    let planar = relative_drift(PlanarLeg::new(LegParams::si()), q0, 1e-11);
    let spatial = relative_drift(SpatialLeg::new(LegParams::si()), q0, 1e-11);
    assert!(planar <= 1e-9, "planar: relative energy drift {planar:e}");
    assert!(
        spatial <= 1e-9,
        "spatial: relative energy drift {spatial:e}"
    );
}

#[test]
fn looser_tolerance_drifts_more() {
    // The drift measures the integrator, not a constant: a loose tolerance must show it.
    let q0 = Vector3::new(0.0, -std::f64::consts::PI, 0.0);
    let loose = relative_drift(PlanarLeg::new(LegParams::paper()), q0, 1e-4);
    assert!(
        loose > 1e-7,
        "relative energy drift at rtol 1e-4 is {loose:e}"
    );
}
