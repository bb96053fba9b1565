//! One RK4 step per tick stays stable for every friction level: driven swings and the coast to
//! rest at the recorder's 2 ms and 1 ms ticks (and, for stiction, the longest step it allows,
//! 1.25·T_s, and the T_s/4 sub-step the sim and the replay use) stay bounded, do not chatter,
//! and follow a 0.25 ms reference (0.125 ms for the sub-step).

use dynamics::{
    FrictionModel, JointActuator, JointFriction, LegParams, LegState, Plant, SpatialLeg, Vector3,
};

use dynamics::Command;

/// One tick of `dt` per command sample (duty sampled at the tick, held), each tick integrated
/// in `substeps` RK4 steps: `substeps` = 1 is the recorder's sim, more is a reference with the
/// very same held input.
fn run_ticks(
    plant: &Plant<SpatialLeg>,
    initial: LegState,
    dt: f64,
    secs: f64,
    substeps: usize,
) -> Vec<LegState> {
    let mut states = vec![initial];
    let mut s = initial;
    for k in 0..(secs / dt).round() as usize {
        let command = Command::Duty(duty(k as f64 * dt));
        for _ in 0..substeps {
            s = plant.step_rk4(&s, &command, dt / substeps as f64).unwrap();
        }
        states.push(s);
    }
    states
}

/// Friction of the recorder's sim-truth order (Coulomb 0.02–0.06 N·m, viscous 0.005–0.02),
/// breakaway 1.5× Coulomb.
fn plant(model: FrictionModel) -> Plant<SpatialLeg> {
    Plant::with_actuators(
        SpatialLeg::new(LegParams::si()),
        std::array::from_fn(|j| JointActuator {
            friction: JointFriction {
                model,
                coulomb_nm: [0.05, 0.03, 0.02][j],
                breakaway_nm: [0.075, 0.045, 0.03][j],
                viscous_nm_s_per_rad: [0.01, 0.02, 0.005][j],
                ..JointFriction::default()
            },
            ..JointActuator::default()
        }),
    )
}

/// Sine duties like `sample_logs/sine.mcap` (0.4 at 0.5 / 1 / 2 Hz) with a rest at 0.6–1.2 s
/// and the duty off after 4 s: swings, stops, breakaways and a coast to rest.
fn duty(t: f64) -> Vector3<f64> {
    if (0.6..1.2).contains(&t) || t >= 4.0 {
        return Vector3::zeros();
    }
    let w = std::f64::consts::TAU;
    Vector3::new(
        0.4 * (w * 0.5 * t).sin(),
        0.4 * (w * t).sin(),
        0.4 * (w * 2.0 * t).sin(),
    )
}

/// Σ |q̇(k+1) − q̇(k)| per joint: chatter shows as a total variation far above the reference's.
fn total_variation(states: &[LegState]) -> Vector3<f64> {
    states.windows(2).fold(Vector3::zeros(), |tv, w| {
        tv + (w[1].qd_rad_s - w[0].qd_rad_s).abs()
    })
}

#[test]
fn one_rk4_step_per_tick_is_stable_and_follows_a_fine_reference() {
    let initial = LegState::new(Vector3::new(0.0, 0.3, -0.2), Vector3::zeros());
    let secs = 6.0;
    for model in FrictionModel::ALL {
        let p = plant(model);
        let mut steps = vec![0.002, 0.001];
        if let Some((_, longest)) = p.max_rk4_step_secs() {
            steps.push(longest);
        }
        if let Some((_, substep)) = p.substep_secs() {
            steps.push(substep);
        }
        for dt in steps {
            let states = run_ticks(&p, initial, dt, secs, 1);
            // 0.25 ms steps, and at least four per step (0.125 ms for the sub-step).
            let fine = ((dt / 0.00025).round() as usize).max(4);
            let reference = run_ticks(&p, initial, dt, secs, fine);
            let tv_ref = total_variation(&reference);
            let mut error = 0.0f64;
            for (k, s) in states.iter().enumerate() {
                assert!(
                    s.qd_rad_s.amax() < 30.0,
                    "{model} dt {dt}: blew up at tick {k}"
                );
                error = error.max((s.q_rad - reference[k].q_rad).amax());
            }
            let tv = total_variation(&states);
            let last = states.last().unwrap();
            eprintln!(
                "{model} dt {dt}: max |q − q_ref| {error:.2e} rad, total variation of q̇ {:.3?} \
                 (ref {:.3?}), final |q̇| {:.1e}",
                tv.as_slice(),
                tv_ref.as_slice(),
                last.qd_rad_s.amax()
            );
            for j in 0..3 {
                assert!(
                    tv[j] <= 1.05 * tv_ref[j] + 0.05,
                    "{model} dt {dt} joint {j}: total variation {} vs {} (chatter)",
                    tv[j],
                    tv_ref[j]
                );
            }
            // Measured: the smooth levels 3.0e-4 (2 ms) and 2.3e-6 (1 ms); stiction (T_s = 2 ms)
            // 2.3e-3 (2 ms), 1.4e-3 (1 ms), 3.7e-3 (2.5 ms) and 2.8e-4 (the 0.5 ms sub-step),
            // its friction flipping by the breakaway within a step at every reversal
            // (docs/model.md). Blow-up or chatter is far above.
            let tolerance = match (model, dt) {
                (FrictionModel::Stiction, dt) if dt < 0.00075 => 1e-3,
                (FrictionModel::Stiction, _) => 1e-2,
                (_, dt) if dt > 0.0015 => 2e-3,
                _ => 1e-4,
            };
            assert!(
                error < tolerance,
                "{model} dt {dt}: {error} rad off the reference"
            );
            // Two seconds after the duty goes off the leg is at rest (or, with the smoothed
            // models, creeping at under 0.05 rad/s).
            let rest = if model == FrictionModel::Stiction {
                1e-9
            } else {
                0.05
            };
            assert!(last.qd_rad_s.amax() < rest, "{model} dt {dt}: {last:?}");
        }
    }
}
