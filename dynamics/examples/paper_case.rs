//! Prints the paper's case (Table IV) at a given rtol: `cargo run -p dynamics --example paper_case -- 1e-10`.
use dynamics::*;
fn main() {
    let rtol: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e-10);
    let sim = Simulation {
        plant: Plant::rigid(PlanarLeg::new(LegParams::paper())),
        initial: LegState::new(
            Vector3::new(0.0, -std::f64::consts::PI, 0.0),
            Vector3::zeros(),
        ),
        start_secs: 0.0,
        commands: CommandSchedule::Constant(Command::Torque(Vector3::zeros())),
        integrator: Integrator::Dopri5(Dopri5Options::with_rtol(rtol)),
    };
    let t = sim.run(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
    for (ti, s) in t.times_secs.iter().zip(&t.states) {
        println!(
            "{ti} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6}",
            s.q_rad[0], s.qd_rad_s[0], s.q_rad[1], s.qd_rad_s[1], s.q_rad[2], s.qd_rad_s[2]
        );
    }
    println!("{:?}", t.stats);
}
