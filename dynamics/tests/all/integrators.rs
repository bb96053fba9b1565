//! Orders of convergence and the held-command schedule.

use dynamics::nalgebra::SVector;
use dynamics::{
    Command, CommandSchedule, Dopri5, Dopri5Options, GearMotor, Integrator, JointActuator,
    LegParams, LegState, Plant, SimError, Simulation, SpatialLeg, Vector3, rk4_step,
};

/// The harmonic oscillator ẍ = −x, exact solution (cos t, −sin t).
fn oscillator(_t: f64, y: &SVector<f64, 2>) -> SVector<f64, 2> {
    SVector::<f64, 2>::new(y[1], -y[0])
}

fn rk4_error(h: f64) -> f64 {
    let n = (1.0 / h).round() as usize;
    let mut y = SVector::<f64, 2>::new(1.0, 0.0);
    for k in 0..n {
        y = rk4_step(oscillator, k as f64 * h, &y, h);
    }
    (y - SVector::<f64, 2>::new(1f64.cos(), -1f64.sin())).amax()
}

#[test]
fn rk4_is_fourth_order() {
    let ratio = rk4_error(0.02) / rk4_error(0.01);
    assert!(
        (ratio - 16.0).abs() < 1.0,
        "error ratio {ratio} on halving h (16 for order 4)"
    );
}

#[test]
fn dopri5_meets_its_tolerance_and_hits_outputs_exactly() {
    for rtol in [1e-6, 1e-9, 1e-12] {
        let mut d = Dopri5::new(Dopri5Options::with_rtol(rtol));
        let outputs: Vec<f64> = (1..=10).map(|i| i as f64).collect();
        let mut seen = Vec::new();
        d.integrate(
            oscillator,
            0.0,
            SVector::<f64, 2>::new(1.0, 0.0),
            10.0,
            &outputs,
            |t, y| seen.push((t, *y)),
        )
        .unwrap();
        assert_eq!(seen.iter().map(|s| s.0).collect::<Vec<_>>(), outputs);
        let worst = seen
            .iter()
            .map(|(t, y)| (y - SVector::<f64, 2>::new(t.cos(), -t.sin())).amax())
            .fold(0.0, f64::max);
        // Global error over ten steps of error control stays within a small multiple of rtol.
        assert!(worst < 100.0 * rtol, "rtol {rtol}: error {worst:e}");
    }
}

#[test]
fn dopri5_error_falls_with_the_fifth_power_of_the_step() {
    // Force fixed steps through max_step with a loose tolerance, and compare two step sizes.
    let err = |h: f64| {
        let mut d = Dopri5::new(Dopri5Options {
            rtol: 1.0,
            atol: 1.0,
            max_step_secs: h,
            max_steps: 1_000_000,
        });
        let y = d
            .integrate(
                oscillator,
                0.0,
                SVector::<f64, 2>::new(1.0, 0.0),
                2.0,
                &[],
                |_, _| {},
            )
            .unwrap();
        (y - SVector::<f64, 2>::new(2f64.cos(), -2f64.sin())).amax()
    };
    let ratio = err(0.1) / err(0.05);
    assert!(
        ratio > 28.0 && ratio < 36.0,
        "error ratio {ratio} on halving h (32 for order 5)"
    );
}

fn driven_leg() -> Plant<SpatialLeg> {
    Plant::with_actuators(
        SpatialLeg::new(LegParams::si()),
        [JointActuator {
            motor: GearMotor::pololu_37d_50_1(),
            ..Default::default()
        }; 3],
    )
}

#[test]
fn rk4_schedule_equals_a_control_loop_stepping_the_plant() {
    // The recorder's sim leg steps the plant by RK4 once per tick with the duty held; simulating
    // the logged duties with RK4 at the tick must give the same states to rounding.
    let plant = driven_leg();
    let dt = 0.002;
    let times: Vec<f64> = (0..200).map(|k| k as f64 * dt).collect();
    let duties: Vec<Command> = (0..200)
        .map(|k| Command::Duty(Vector3::new((k as f64 * 0.05).sin(), 0.4, -0.3)))
        .collect();
    let mut state = LegState::new(Vector3::new(0.1, -0.2, 0.3), Vector3::zeros());
    let mut looped = vec![state];
    for c in &duties[..199] {
        state = plant.step_rk4(&state, c, dt).unwrap();
        looped.push(state);
    }
    let sim = Simulation {
        plant,
        initial: looped[0],
        start_secs: 0.0,
        commands: CommandSchedule::Held {
            times_secs: times.clone(),
            commands: duties,
        },
        integrator: Integrator::Rk4 { dt_secs: dt },
    };
    let traj = sim.run(&times).unwrap();
    for (a, b) in traj.states.iter().zip(&looped) {
        assert!((a.q_rad - b.q_rad).amax() < 1e-12 && (a.qd_rad_s - b.qd_rad_s).amax() < 1e-10);
    }
    // And RK4 converges to the adaptive solution as its step shrinks: at the tick it is within
    // a twentieth of an encoder count (2π/3200 rad), at a quarter tick much closer still.
    let adaptive = Simulation {
        integrator: Integrator::Dopri5(Dopri5Options::with_rtol(1e-11)),
        ..sim.clone()
    };
    let reference = adaptive.run(&times).unwrap();
    let gap = |traj: &dynamics::Trajectory| {
        traj.states
            .iter()
            .zip(&reference.states)
            .map(|(a, b)| (a.q_rad - b.q_rad).amax())
            .fold(0.0, f64::max)
    };
    let quarter = Simulation {
        integrator: Integrator::Rk4 { dt_secs: dt / 4.0 },
        ..sim
    }
    .run(&times)
    .unwrap();
    let (gap_tick, gap_quarter) = (gap(&traj), gap(&quarter));
    assert!(gap_tick < 1e-4, "RK4 at 2 ms vs adaptive: {gap_tick:e} rad");
    assert!(
        gap_quarter < gap_tick / 8.0,
        "RK4 at 0.5 ms: {gap_quarter:e} rad, at 2 ms: {gap_tick:e} rad"
    );
}

#[test]
fn held_commands_change_only_at_their_sample_times() {
    // A torque pulse held on [0.1, 0.2) and zero otherwise equals three chained constant runs.
    let plant = Plant::rigid(SpatialLeg::new(LegParams::si()));
    let pulse = Vector3::new(0.3, -0.2, 0.05);
    let schedule = CommandSchedule::Held {
        times_secs: vec![0.0, 0.1, 0.2],
        commands: vec![
            Command::Torque(Vector3::zeros()),
            Command::Torque(pulse),
            Command::Torque(Vector3::zeros()),
        ],
    };
    let options = Dopri5Options::with_rtol(1e-12);
    let initial = LegState::new(Vector3::new(0.2, 0.3, -0.4), Vector3::zeros());
    let held = Simulation {
        plant,
        initial,
        start_secs: 0.0,
        commands: schedule,
        integrator: Integrator::Dopri5(options),
    }
    .run(&[0.3])
    .unwrap();
    let mut state = initial;
    for (t0, t1, tau) in [
        (0.0, 0.1, Vector3::zeros()),
        (0.1, 0.2, pulse),
        (0.2, 0.3, Vector3::zeros()),
    ] {
        let piece = Simulation {
            plant,
            initial: state,
            start_secs: t0,
            commands: CommandSchedule::Constant(Command::Torque(tau)),
            integrator: Integrator::Dopri5(options),
        };
        state = piece.run(&[t1]).unwrap().states[0];
    }
    assert!((held.states[0].q_rad - state.q_rad).amax() < 1e-9);
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let rigid = Plant::rigid(SpatialLeg::new(LegParams::si()));
    let sim = Simulation {
        plant: rigid,
        initial: LegState::default(),
        start_secs: 0.0,
        commands: CommandSchedule::Constant(Command::Duty(Vector3::zeros())),
        integrator: Integrator::Rk4 { dt_secs: 0.001 },
    };
    assert_eq!(sim.run(&[0.1]).unwrap_err(), SimError::DutyWithoutActuators);
    let sim = Simulation {
        commands: CommandSchedule::Constant(Command::Torque(Vector3::zeros())),
        ..sim
    };
    assert!(matches!(
        sim.run(&[0.2, 0.1]),
        Err(SimError::OutputTimesNotSorted { index: 1, .. })
    ));
    let bad_step = Simulation {
        integrator: Integrator::Rk4 { dt_secs: 0.0 },
        ..sim.clone()
    };
    assert!(matches!(
        bad_step.run(&[0.1]),
        Err(SimError::InvalidStep { .. })
    ));
    let held = Simulation {
        commands: CommandSchedule::Held {
            times_secs: vec![0.0, 0.0],
            commands: vec![Command::Torque(Vector3::zeros()); 2],
        },
        ..sim
    };
    assert!(matches!(
        held.run(&[0.1]),
        Err(SimError::CommandTimesInvalid { index: 1 })
    ));
}
