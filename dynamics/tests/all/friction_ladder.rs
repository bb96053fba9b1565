//! The friction ladder's curves: the default level gives the numbers of the model before the
//! ladder bit for bit, the Stribeck curve is continuous and breaks away where its parameters say,
//! and the stiction level's slipping branch is the Stribeck curve without smoothing.

use dynamics::{
    AdaptiveOptions, Command, CommandSchedule, DecayMode, FrictionModel, GearMotor, Integrator,
    JointActuator, JointFriction, L298Driver, LegParams, LegState, Plant, Simulation, SpatialLeg,
    Vector3,
};

fn fnv(hash: &mut u64, x: f64) {
    for b in x.to_bits().to_le_bytes() {
        *hash ^= u64::from(b);
        *hash = hash.wrapping_mul(0x0100_0000_01b3);
    }
}

fn trajectory_hash(sim: &Simulation<SpatialLeg>) -> u64 {
    let out: Vec<f64> = (0..=400).map(|k| k as f64 * 0.005).collect();
    let mut hash = 0xcbf2_9ce4_8422_2325;
    for s in &sim.run(&out).unwrap().states {
        for i in 0..3 {
            fnv(&mut hash, s.q_rad[i]);
            fnv(&mut hash, s.qd_rad_s[i]);
        }
    }
    hash
}

/// FNV-1a of every state bit of these runs, computed with the model before the friction ladder
/// and the current limit (commit b2206c2's model, the same scenarios without the new fields),
/// with std's sin/cos (the trig table was removed afterwards, which changed the last bits of
/// every trajectory; recomputed on the branch that removed it, before the ladder was merged).
///
/// The torque runs' hash was recomputed once more when the friction's tanh became one `exp`
/// between |x| = 0.5 and 20 (`friction.rs`, `TANH_BY_EXP_ABOVE`; within 1 ulp of 1 of libm's):
/// with libm's tanh this code gave 0xbc37_6137_5ad9_00b8 for them, b2206c2's hash, so the new
/// value is the model before the ladder with the new tanh. The duty runs' hashes did not move.
const BEFORE_THE_LADDER: [(DecayMode, u64, u64); 2] = [
    (
        DecayMode::Fast,
        0x24f2_07e2_1f99_cb8c,
        0xaf08_39f9_e5b3_fd3e,
    ),
    (
        DecayMode::Slow,
        0x28ea_2414_9e19_f146,
        0xaf08_39f9_e5b3_fd3e,
    ),
];

#[test]
fn default_level_without_limit_is_the_model_before_the_ladder_bit_for_bit() {
    for (decay, duty_hash, torque_hash) in BEFORE_THE_LADDER {
        let drives: [JointActuator; 3] = std::array::from_fn(|j| JointActuator {
            motor: GearMotor::pololu_37d_50_1(),
            driver: L298Driver {
                decay,
                supply_voltage_v: 12.0 + j as f64,
                current_limit_a: None,
                ..L298Driver::default()
            },
            friction: JointFriction {
                coulomb_nm: 0.02 + 0.01 * j as f64,
                viscous_nm_s_per_rad: 0.01,
                smoothing_rad_s: 0.05,
                ..JointFriction::default()
            },
        });
        let plant = Plant::with_actuators(SpatialLeg::new(LegParams::si()), drives);
        // Duties up to 1 (3.2–3.8 A at stall: the current limit would matter), RK4 at 2 ms.
        let times: Vec<f64> = (0..1000).map(|k| k as f64 * 0.002).collect();
        let commands = times
            .iter()
            .map(|&t| {
                Command::Duty(Vector3::new(
                    (t * 3.0).sin(),
                    0.9 * (t * 5.0).cos(),
                    0.6 * (t * 7.0 + 1.0).sin(),
                ))
            })
            .collect();
        let duty = Simulation {
            plant,
            initial: LegState::new(Vector3::new(0.1, 0.5, -0.3), Vector3::zeros()),
            start_secs: 0.0,
            commands: CommandSchedule::Held {
                times_secs: times,
                commands,
            },
            integrator: Integrator::Rk4 { dt_secs: 0.002 },
        };
        assert_eq!(trajectory_hash(&duty), duty_hash, "{decay:?} duty");
        // Torque commands through the same drives' friction, adaptive integrator.
        let torque = Simulation {
            plant,
            initial: LegState::new(Vector3::new(0.2, 1.0, 0.4), Vector3::new(0.5, 0.0, -1.0)),
            start_secs: 0.0,
            commands: CommandSchedule::Constant(Command::Torque(Vector3::new(0.1, -0.2, 0.03))),
            integrator: Integrator::Dopri5(AdaptiveOptions::with_rtol(1e-8)),
        };
        assert_eq!(trajectory_hash(&torque), torque_hash, "{decay:?} torque");
    }
}

fn stribeck(smoothing_rad_s: f64) -> JointFriction {
    JointFriction {
        model: FrictionModel::Stribeck,
        coulomb_nm: 0.05,
        breakaway_nm: 0.09,
        viscous_nm_s_per_rad: 0.01,
        stribeck_velocity_rad_s: 0.1,
        smoothing_rad_s,
        ..JointFriction::default()
    }
}

/// The largest dry friction τ_f − b·q̇ over 0 < q̇ < 1 rad/s, on a 1e-5 rad/s grid.
fn peak_dry_friction(f: &JointFriction) -> f64 {
    (1..100_000)
        .map(|k| {
            let qd = k as f64 * 1e-5;
            f.friction_torque_nm(qd) - f.viscous_nm_s_per_rad * qd
        })
        .fold(0.0, f64::max)
}

#[test]
fn stribeck_curve_is_continuous_with_the_slope_its_parameters_allow() {
    for smoothing in [0.05, 0.01, 0.002] {
        let f = stribeck(smoothing);
        // |dτ/dq̇| ≤ τ_s/ω_s + (τ_s − τ_c)·√2·e^(−½)/v_s + b.
        let lipschitz = 0.09 / smoothing + 0.04 * 2f64.sqrt() * (-0.5f64).exp() / 0.1 + 0.01;
        let h = 1e-5;
        let mut worst = 0.0f64;
        for k in -200_000..200_000 {
            let qd = k as f64 * h;
            let jump = (f.friction_torque_nm(qd + h) - f.friction_torque_nm(qd)).abs();
            worst = worst.max(jump / h);
        }
        assert!(
            worst <= lipschitz,
            "ω_s {smoothing}: slope {worst} > {lipschitz}"
        );
        // Odd, zero at rest.
        assert_eq!(f.friction_torque_nm(0.0), 0.0);
        assert_eq!(f.friction_torque_nm(-0.3), -f.friction_torque_nm(0.3));
    }
}

#[test]
fn stribeck_breakaway_is_tau_s_and_it_falls_to_coulomb() {
    // With the sign smoothed over ω_s ≪ v_s the peak is the breakaway τ_s.
    let sharp = stribeck(0.1 / 50.0);
    let peak = peak_dry_friction(&sharp);
    assert!(peak > 0.99 * 0.09 && peak <= 0.09, "peak {peak}");
    // Fast, the dry part is Coulomb.
    let fast = sharp.friction_torque_nm(2.0) - 0.01 * 2.0;
    assert!((fast - 0.05).abs() < 1e-12, "{fast}");
    // At the default ω_s = 0.05 = v_s/2 the smoothing eats into the excess (docs/model.md).
    let default = peak_dry_friction(&stribeck(0.05));
    eprintln!(
        "Stribeck peak at ω_s = v_s/50: {peak:.5} N·m, at ω_s = v_s/2: {default:.5} N·m \
         (τ_c 0.05, τ_s 0.09)"
    );
    assert!(default < peak && default > 0.05);
    // With τ_s = τ_c the level is the CoulombViscous curve.
    let flat = JointFriction {
        breakaway_nm: 0.05,
        ..stribeck(0.05)
    };
    let cv = JointFriction {
        model: FrictionModel::CoulombViscous,
        ..flat
    };
    for qd in [-1.0, -0.02, 0.0, 0.003, 0.4] {
        assert!((flat.friction_torque_nm(qd) - cv.friction_torque_nm(qd)).abs() < 1e-17);
    }
}

#[test]
fn stiction_slips_on_the_unsmoothed_stribeck_curve() {
    let f = JointFriction {
        model: FrictionModel::Stiction,
        ..stribeck(0.05)
    };
    // Just off rest it is the full breakaway, not a smoothed fraction of it.
    assert!((f.friction_torque_nm(1e-9) - 0.09).abs() < 1e-10);
    assert!((f.friction_torque_nm(-1e-9) + 0.09).abs() < 1e-10);
    // At rest the friction is a constraint force the plant resolves (`stiction.rs`).
    assert_eq!(f.friction_torque_nm(0.0), 0.0);
    for qd in [0.05, 0.1, 0.5] {
        assert_eq!(
            f.friction_torque_nm(qd),
            f.stribeck_curve_nm(qd) + 0.01 * qd,
            "q̇ {qd}"
        );
    }
    // A drive's slipping torque carries the motor's own friction in the same unsmoothed way.
    let drive = JointActuator {
        friction: f,
        ..JointActuator::default()
    };
    let tau_m = drive.motor.no_load_friction_nm();
    let expected = drive.drive_torque_nm(0.3, 0.2) - tau_m - f.friction_torque_nm(0.2);
    assert_eq!(drive.joint_torque_nm(0.3, 0.2), expected);
}
