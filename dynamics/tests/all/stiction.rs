//! The `Stiction` level holds a loaded joint where the smoothed Coulomb model creeps, breaks away
//! at the torque its parameters say, holds joints against the coupling of a neighbour that
//! slips, and brings a joint with residual velocity to rest within v·T_s.

use dynamics::{
    Command, FrictionModel, JointActuator, JointFriction, LegModel, LegParams, LegState, Plant,
    SimError, SpatialLeg, Vector3,
};

/// The thigh at 0.3 rad carries this much gravity torque, N·m (checked below).
const THIGH_GRAVITY_NM: f64 = 0.107;

/// A spatial leg whose joints have the given friction and the default drive (motor no-load
/// friction τ_m = 0.077 N·m on top).
pub fn leg(friction: [JointFriction; 3]) -> Plant<SpatialLeg> {
    Plant::with_actuators(
        SpatialLeg::new(LegParams::si()),
        friction.map(|friction| JointActuator {
            friction,
            ..JointActuator::default()
        }),
    )
}

/// Coulomb τ_c and breakaway τ_s per joint at one level. Joint 1 carries the leg's offset weight
/// (0.56 N·m at q1 = 0), the thigh 0.107 N·m at q2 = 0.3, the knee 0.017 N·m.
pub fn friction(
    model: FrictionModel,
    coulomb_nm: [f64; 3],
    breakaway_nm: [f64; 3],
) -> [JointFriction; 3] {
    std::array::from_fn(|j| JointFriction {
        model,
        coulomb_nm: coulomb_nm[j],
        breakaway_nm: breakaway_nm[j],
        viscous_nm_s_per_rad: 0.01,
        ..JointFriction::default()
    })
}

/// The recorder's sim: one RK4 step per tick with the duty held; returns every state.
pub fn run_ticks(
    plant: &Plant<SpatialLeg>,
    initial: LegState,
    duty: impl Fn(f64) -> Vector3<f64>,
    dt_secs: f64,
    secs: f64,
) -> Vec<LegState> {
    let n = (secs / dt_secs).round() as usize;
    let mut states = Vec::with_capacity(n + 1);
    states.push(initial);
    let mut s = initial;
    for k in 0..n {
        s = plant
            .step_rk4(&s, &Command::Duty(duty(k as f64 * dt_secs)), dt_secs)
            .unwrap();
        states.push(s);
    }
    states
}

fn max_drift(states: &[LegState], joint: usize) -> f64 {
    let q0 = states[0].q_rad[joint];
    states
        .iter()
        .map(|s| (s.q_rad[joint] - q0).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_held_thigh_sticks_where_smoothed_coulomb_creeps() {
    let q0 = Vector3::new(0.0, 0.3, 0.0);
    let g = SpatialLeg::new(LegParams::si()).gravity_torque(&q0);
    assert!((g[1] - THIGH_GRAVITY_NM).abs() < 1e-3, "{g:?}");
    // Dry friction above every joint's gravity torque, in both models: the smoothed one's
    // τ_c + τ_m and the stick-slip one's breakaway τ_s + τ_m.
    let coulomb = [0.6, 0.1, 0.02];
    let breakaway = [0.7, 0.15, 0.03];
    let at_rest = LegState::new(q0, Vector3::zeros());
    let zero = |_| Vector3::zeros();
    let sticking = leg(friction(FrictionModel::Stiction, coulomb, breakaway));
    let (_, longest) = sticking
        .max_rk4_step_secs()
        .expect("a stiction plant has a limit");
    let (_, substep) = sticking.substep_secs().expect("a stiction plant sub-steps");
    // The recorder's ticks, the longest step T_s allows and the sub-step the sim takes.
    for dt in [0.002, 0.001, longest, substep] {
        let stuck = run_ticks(&sticking, at_rest, zero, dt, 10.0);
        for j in 0..3 {
            // At rest and below breakaway the stuck joint's acceleration is exactly zero.
            assert_eq!(max_drift(&stuck, j), 0.0, "joint {j} at dt {dt}");
        }
    }
    let creeping = run_ticks(
        &leg(friction(FrictionModel::CoulombViscous, coulomb, breakaway)),
        at_rest,
        zero,
        0.002,
        10.0,
    );
    let crept = max_drift(&creeping, 1);
    eprintln!(
        "thigh from 0.3 rad, 10 s: coulomb_viscous ends at {:.4} rad, stiction at 0.3",
        creeping.last().unwrap().q_rad[1]
    );
    assert!(crept > 0.05, "the smoothed model crept only {crept} rad");
}

#[test]
fn breakaway_is_the_torque_the_parameters_say() {
    // Hanging straight down (no gravity torque on the thigh) with joint 1 held against the leg's
    // offset weight; the thigh's drive torque η·N·k·i at stall, below the current limit, is
    // linear in duty.
    let q0 = Vector3::zeros();
    let plant = leg(friction(
        FrictionModel::Stiction,
        [0.6, 0.1, 0.02],
        [0.8, 0.15, 0.03],
    ));
    let a = plant.actuators.unwrap()[1];
    let breakaway = a.motor.no_load_friction_nm() + 0.15;
    // Duty 0.1 draws 0.32 A, well below the current limit, where torque is linear in duty.
    let torque_per_duty = a.drive_torque_nm(0.1, 0.0) / 0.1;
    assert!(a.current_a(0.2, 0.0) < 1.0);
    let at_rest = LegState::new(q0, Vector3::zeros());
    for (ratio, holds) in [(0.98, true), (0.999, true), (1.001, false), (1.02, false)] {
        let d = ratio * breakaway / torque_per_duty;
        let states = run_ticks(&plant, at_rest, |_| Vector3::new(0.0, d, 0.0), 0.002, 1.0);
        let moved = max_drift(&states, 1);
        if holds {
            assert_eq!(moved, 0.0, "{ratio}·breakaway moved the thigh by {moved}");
        } else {
            assert!(
                moved > 1e-4,
                "{ratio}·breakaway moved the thigh only {moved}"
            );
        }
    }
}

#[test]
fn stuck_joints_hold_against_a_neighbour_that_slips() {
    // Joint 1's breakaway is below the leg's offset weight: it falls sideways, and its
    // acceleration pushes on the thigh and knee through M's off-diagonal terms. They stay put.
    let q0 = Vector3::new(0.0, 0.3, -0.4);
    let plant = leg(friction(
        FrictionModel::Stiction,
        [0.1, 0.3, 0.1],
        [0.1, 0.4, 0.15],
    ));
    let states = run_ticks(
        &plant,
        LegState::new(q0, Vector3::zeros()),
        |_| Vector3::zeros(),
        0.002,
        2.0,
    );
    assert!(max_drift(&states, 0) > 0.3, "joint 1 should swing");
    assert_eq!(max_drift(&states, 1), 0.0);
    assert_eq!(max_drift(&states, 2), 0.0);
    // The friction that holds them differs from their own gravity load: the coupling is real.
    let s = states[50];
    let tau = plant
        .joint_torque_nm(&s, &Command::Duty(Vector3::zeros()))
        .unwrap();
    let g = plant.model.gravity_torque(&s.q_rad);
    let needed = plant.model.inverse_dynamics(
        &s.q_rad,
        &s.qd_rad_s,
        &plant
            .acceleration(&s, &Command::Duty(Vector3::zeros()))
            .unwrap(),
    );
    assert!((tau[1] - g[1]).abs() > 1e-3, "τ2 {} vs G2 {}", tau[1], g[1]);
    // τ is the torque of the equations of motion (rotor inertia aside, which is zero on a
    // joint that does not accelerate).
    assert!((needed[1] - tau[1]).abs() < 1e-12 && (needed[2] - tau[2]).abs() < 1e-12);
}

#[test]
fn residual_velocity_comes_to_rest_within_v_times_ts() {
    // A thigh that is held but moving, against gravity (+) and with it (−): at speeds where the
    // friction can stop it at once (|r + M̃_22·v/T_s| ≤ τ_m + τ_s); faster, it first slips.
    let q0 = Vector3::new(0.0, 0.3, 0.0);
    let fr = friction(FrictionModel::Stiction, [0.6, 0.1, 0.02], [0.7, 0.15, 0.03]);
    let ts = fr[1].stick_time_constant_secs;
    let plant = leg(fr);
    // The sub-step the sim and the replay integrate at (T_s/4).
    let (_, h) = plant.substep_secs().unwrap();
    for v in [0.05, -0.015, 0.01, 1e-4, 5e-7, -5e-7] {
        let states = run_ticks(
            &plant,
            LegState::new(q0, Vector3::new(0.0, v, 0.0)),
            |_| Vector3::zeros(),
            h,
            2.0,
        );
        let travel = states.last().unwrap().q_rad[1] - q0[1];
        // Forward it travels at most v·T_s (the exponential decay; RK4 at T_s/4 within 1e-6 of
        // it). Moving up, gravity may stop it before the aim does: then RK4's one step across
        // q̇ = 0 ends with a speed of at most h·|G|/M̃_22, which the hold absorbs within
        // another h·T_s·|G|/M̃_22 backwards (9e-5 rad here).
        let m22 = plant.model.mass_matrix(&q0)[(1, 1)] + plant.armature_kg_m2()[1];
        let back = h * ts * THIGH_GRAVITY_NM / m22;
        eprintln!(
            "thigh stuck at {v} rad/s travels {travel:e} rad (v·T_s = {:e}, back ≤ {back:e})",
            v * ts
        );
        let forward = travel * v.signum();
        assert!(
            forward <= v.abs() * ts * (1.0 + 1e-6) && forward >= -back,
            "v {v}: travelled {travel}"
        );
        // Then at rest for good: the last second moves by less than 1e-12 rad.
        let late = &states[states.len() / 2..];
        assert!(max_drift(late, 1) < 1e-12, "v {v}");
        // Its velocity changes sign at most once (moving up, gravity alone stops it faster than
        // the aim −q̇/T_s, so friction lets go until q̇ crosses 0, then holds), and its speed
        // never grows after that.
        let qd: Vec<f64> = states.iter().map(|s| s.qd_rad_s[1]).collect();
        let flips: Vec<usize> = (1..qd.len()).filter(|&k| qd[k] * qd[k - 1] < 0.0).collect();
        assert!(flips.len() <= 1, "v {v}: sign changes at ticks {flips:?}");
        let settled = flips.first().map_or(0, |&k| k + 1);
        for w in qd[settled..].windows(2) {
            assert!(
                w[1].abs() <= w[0].abs(),
                "v {v}: speed grew from {} to {}",
                w[0],
                w[1]
            );
        }
    }
}

#[test]
fn steps_too_long_for_the_stick_time_constant_are_refused() {
    let plant = leg(friction(FrictionModel::Stiction, [0.0; 3], [0.0; 3]));
    let s = LegState::default();
    let err = plant
        .step_rk4(&s, &Command::Duty(Vector3::zeros()), 0.02)
        .unwrap_err();
    assert_eq!(
        err,
        SimError::StepTooLongForStiction {
            joint: 0,
            step_secs: 0.02,
            max_step_secs: 1.25 * 0.002,
        }
    );
    assert!(
        err.to_string().contains("stick_time_constant_secs"),
        "{err}"
    );
    // The recorder's 2 ms tick is allowed (the sim and the replay sub-step it to T_s/4 for
    // accuracy, `Plant::substep_secs`).
    assert!(
        plant
            .step_rk4(&s, &Command::Duty(Vector3::zeros()), 0.002)
            .is_ok()
    );
    assert_eq!(plant.substep_secs(), Some((0, 0.25 * 0.002)));
}

#[test]
fn a_stuck_joint_does_not_walk_when_its_load_keeps_changing_sign() {
    // The shank hangs plumb (no gravity torque on the knee); hip roll and thigh swing under sine
    // duties, so the knee's load is the coupling alone and reverses many times a second. The
    // knee starts with a residual velocity, sticks, and must then stay where it stuck: a joint
    // whose friction let go at every reversal would be kicked a little each time.
    let plant = leg(friction(
        FrictionModel::Stiction,
        [0.05, 0.02, 0.1],
        [0.05, 0.03, 0.2],
    ));
    let q0 = Vector3::new(0.0, 0.5, -0.5);
    let duty = |t: f64| Vector3::new(0.5 * (9.0 * t).sin(), 0.6 * (13.0 * t).cos(), 0.0);
    let states = run_ticks(
        &plant,
        LegState::new(q0, Vector3::new(0.0, 0.0, 0.01)),
        duty,
        0.002,
        10.0,
    );
    let mut reversals = 0;
    let mut last_sign = 0.0;
    for (k, s) in states.iter().enumerate().step_by(5) {
        let tau = plant
            .joint_torque_nm(s, &Command::Duty(duty(k as f64 * 0.002)))
            .unwrap();
        // The knee's friction is its load (it is stuck): count the load's sign changes.
        if tau[2].signum() != last_sign && tau[2].abs() > 1e-3 {
            reversals += 1;
            last_sign = tau[2].signum();
        }
    }
    assert!(max_drift(&states, 0) > 0.1 && max_drift(&states, 1) > 0.1);
    assert!(reversals > 20, "only {reversals} load reversals");
    let settled = &states[100..];
    let walk = max_drift(settled, 2);
    eprintln!("knee under {reversals} load reversals in 10 s: walked {walk:e} rad");
    assert!(walk < 1e-8, "the knee walked {walk} rad");
}
