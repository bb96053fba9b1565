//! The measured state at the start of a prediction window: the readings and a velocity (and,
//! when joints are sampled away from the hold's start, angle offsets) fitted so the model
//! reproduces the first `state_fit_secs` of measurements.
//!
//! Least squares in p = [v; Δq], x0 = [q_read + Δq; v], by Gauss-Newton with Levenberg-Marquardt
//! damping when a step fails:
//!
//! ```text
//! r(p)_k,j = q̂_j(ts_jk; x0(p)) − q_meas,jk          (ticks s..=fit_end, every joint)
//! (JᵀJ + λ·diag(JᵀJ))·δ = −Jᵀr,  p ← p + δ  if Σr² does not grow
//! ```
//!
//! Differentiating quantised angles directly would put an error of several counts per tick into
//! the velocity, and differences across held commands are biased by the jumps in acceleration.
//! The fit's last accepted simulation is handed back to the replay, which runs the window on
//! from it (the fit window is not simulated twice).
//!
//! The Jacobian is computed at the start, after the first accepted step, and again only when a
//! step with the one in hand fails. Where the plant's f is smooth it is carried along a
//! simulation (`tangent.rs`: one simulation at ~3× the cost of a plain one, instead of one per
//! unknown); with a stick-slip joint it is forward differences of whole simulations. Tried and
//! dropped for speed: Broyden's rank-one update in place of the second Jacobian, or on top of it
//! (1.5× and 1.3× the simulations on a 300 s, 1 kHz sine recording); a fresh carried Jacobian at
//! every step (plain Gauss-Newton: 11.5 carried simulations per window, no faster, as the steps
//! still converge linearly there); docs/analyzer.md lists the rest.

use dynamics::nalgebra::SVector;
use dynamics::{LegModel, LegState, Vector3};
use minibot_log::JOINT_COUNT;

use super::{Context, Predictor, State, Tangent, WARM_STATE_FITS};
use crate::least_squares;

/// A fit's solution and its last Jacobian, for a warm start (see `WarmStart`).
#[derive(Debug, Clone)]
pub(super) struct StateFitCache {
    /// [v; Δq] at the solution.
    p: SVector<f64, 6>,
    /// The last Jacobian of the fit's residuals.
    jac: Vec<Vec<f64>>,
}

/// What [`initial_state`] found.
pub(super) struct StateFit<'a, M> {
    /// The state at tick s.
    pub state: State,
    pub cache: Option<StateFitCache>,
    /// The simulation from `state` over the fit window: the predictor stopped after it and the
    /// angles it emitted for ticks s..; `None` when there was no fit window.
    pub resume: Option<(Predictor<'a, M>, Vec<Vector3<f64>>)>,
    /// Simulations of the fit window run (residuals and Jacobian columns).
    pub simulations: usize,
    /// Of those, simulations that carried the Jacobian along (`tangent.rs`).
    pub tangent_simulations: usize,
}

/// The state at tick `s`, fitted so the model reproduces the measurements of the next
/// `state_fit_secs` best (see the module doc). The unknowns are the velocity and, when some
/// joint is sampled away from the hold's start (so its first reading is not the angle at t_s),
/// the angles too; otherwise the angles are the readings.
pub(super) fn initial_state<'a, M: LegModel>(
    context: Context<'a, M>,
    (s, e): (usize, usize),
    warm: Option<&StateFitCache>,
) -> StateFit<'a, M> {
    let Context {
        plant,
        input,
        options,
    } = context;
    let t = input.hold_times_secs;
    let q_read = input.measured(s);
    let fit_end = (s + 1..e)
        .take_while(|&k| t[k] - t[s] <= options.state_fit_secs)
        .last();
    let Some(fit_end) = fit_end else {
        return StateFit {
            state: LegState::new(q_read, Vector3::zeros()).to_vector(),
            cache: None,
            resume: None,
            simulations: 0,
            tangent_simulations: 0,
        };
    };
    let offset = (0..JOINT_COUNT).any(|j| input.sample_times_secs[j][s] != t[s]);
    let unknowns = if offset { 6 } else { 3 };
    // The chord over the fit window: the start. (A prior pulling the state towards it, to make
    // the minimum unique on a stuck joint, was tried and dropped: on 2 mrad counts it biased the
    // restart states enough to cost the drive fit, 3 instead of 6 parameters identified on the
    // sim leg's 20 s sysid recording.)
    let chord = (input.measured(fit_end) - q_read) / (t[fit_end] - t[s]);
    let start_state = |p: &SVector<f64, 6>| {
        LegState::new(
            q_read + p.fixed_rows::<3>(3),
            p.fixed_rows::<3>(0).into_owned(),
        )
        .to_vector()
    };
    let simulations = std::cell::Cell::new(0);
    let tangent_simulations = std::cell::Cell::new(0);
    // The residuals, the predictor stopped after the fit window and the angles it emitted; with
    // `carry`, also their Jacobian, from the same simulation carrying ∂x/∂p (`tangent.rs`:
    // ∂x0/∂v = [0; I], ∂x0/∂Δq = [I; 0]).
    let simulate = |p: &SVector<f64, 6>, carry: bool| {
        simulations.set(simulations.get() + 1);
        let rows = (fit_end - s + 1 - usize::from(!offset)) * JOINT_COUNT;
        let mut r = Vec::with_capacity(rows);
        let mut emitted = Vec::with_capacity(fit_end - s + 1);
        let mut jac: Option<Vec<Vec<f64>>> = carry.then(|| {
            tangent_simulations.set(tangent_simulations.get() + 1);
            (0..unknowns).map(|_| Vec::with_capacity(rows)).collect()
        });
        let mut predictor = match carry {
            false => Predictor::start(context, s, start_state(p)),
            true => {
                let v0 = Tangent::from_fn(|row, c| {
                    let of_v = c < 3 && row == c + 3;
                    let of_offset = c >= 3 && row == c - 3;
                    if of_v || of_offset { 1.0 } else { 0.0 }
                });
                Predictor::start_with_tangent(context, s, start_state(p), v0)
            }
        };
        predictor.run_tangent_to(fit_end + 1, |k, q, dq_dp| {
            emitted.push(q);
            if k > s || offset {
                let m = input.measured(k);
                for j in 0..JOINT_COUNT {
                    r.push(q[j] - m[j]);
                    for (c, column) in jac.iter_mut().flatten().enumerate() {
                        column.push(dq_dp[(j, c)]);
                    }
                }
            }
        });
        predictor.drop_tangent();
        (r, (predictor, emitted), jac)
    };
    let columns: Vec<usize> = (0..unknowns).collect();
    let jacobian = |p: &SVector<f64, 6>, r0: &[f64]| -> Vec<Vec<f64>> {
        least_squares::jacobian_columns(
            &columns,
            p.as_slice(),
            r0,
            |_, v| 1e-6 * v.abs().max(1.0),
            |x| Some(simulate(&SVector::<f64, 6>::from_column_slice(x), false).0),
        )
    };
    // A simulation and its Jacobian: carried along it where f is smooth, else (a stick-slip
    // joint) from finite differences of whole simulations, which see each step's average.
    // (Stick-slip joints are the only ones that limit the RK4 step.)
    let tangent = plant.max_rk4_step_secs().is_none();
    let simulate_with_jacobian = |p: &SVector<f64, 6>| {
        let (r, run, carried) = simulate(p, tangent);
        let jac = carried.unwrap_or_else(|| jacobian(p, &r));
        (r, run, jac)
    };
    let sum_sq = least_squares::sum_of_squares;
    // `fresh`: the Jacobian was computed at the current p. Warm, the solution and
    // Jacobian of a nearly equal model's replay are the start, and no Jacobian is computed until
    // a step with the cached one fails.
    let (mut p, (mut r0, mut run), mut jac, mut fresh, mut second) = match warm {
        Some(c) if WARM_STATE_FITS && c.jac.len() == unknowns => {
            let (r0, run, _) = simulate(&c.p, false);
            (c.p, (r0, run), c.jac.clone(), false, true)
        }
        _ => {
            // p = [v; Δq]: start from the chord over the fit window and the readings.
            let mut p = SVector::<f64, 6>::zeros();
            p.fixed_rows_mut::<3>(0).copy_from(&chord);
            let (r0, run, jac) = simulate_with_jacobian(&p);
            (p, (r0, run), jac, true, false)
        }
    };
    let mut s0 = sum_sq(&r0);
    // Levenberg-Marquardt damping, off until a step fails with a fresh Jacobian: a joint held
    // by static friction makes the residuals far from linear in the velocity (tanh over ω_s),
    // and a full step can overshoot into a state the integrator cannot follow (NaN).
    let mut lambda = 0.0;
    for _ in 0..24 {
        let mut a = least_squares::normal_matrix(&jac);
        let floor = 1e-12 * a.trace().max(1e-300);
        for c in 0..unknowns {
            a[(c, c)] += lambda * a[(c, c)] + floor;
        }
        let g = least_squares::gradient(&jac, &r0);
        let Some(step) = a.lu().solve(&-g) else { break };
        let mut trial = p;
        for c in 0..unknowns {
            trial[c] += step[c];
        }
        let scale = trial.amax().max(1.0);
        if step.amax() < 1e-9 * scale {
            break;
        }
        let small = step.amax() < 1e-8 * scale;
        // The first trial is nearly always accepted, and its Jacobian is wanted then: carried
        // along, it costs less than a second simulation of the trial.
        let (r, trial_run, trial_jac) = simulate(&trial, tangent && !second);
        let s_trial = sum_sq(&r);
        if s_trial <= s0 {
            p = trial;
            r0 = r;
            run = trial_run;
            s0 = s_trial;
            lambda = if lambda < 1e-6 { 0.0 } else { lambda / 10.0 };
            fresh = false;
            if !second {
                jac = match trial_jac {
                    Some(jac) => jac,
                    None => jacobian(&p, &r0),
                };
                fresh = true;
                second = true;
            }
        } else if !fresh && small {
            // Within ten times the tolerance, a step with the reused Jacobian that fails is the
            // reused Jacobian's minimum (Jᵀr = 0 for the Jacobian of an earlier p) sitting a
            // hair off the true one (Σr² grew by ~6e-13 of itself on the 1 kHz sine
            // recording). A fresh Jacobian costs `unknowns` simulations; stopping here saved 6 %
            // of them there and moved the report's numbers by at most 1.5e-6 of themselves.
            break;
        } else if !fresh {
            if tangent {
                // The same residuals and run to the bit, now with their Jacobian.
                (r0, run, jac) = simulate_with_jacobian(&p);
            } else {
                jac = jacobian(&p, &r0);
            }
            fresh = true;
        } else if lambda >= 1e3 {
            break;
        } else {
            lambda = if lambda == 0.0 { 1e-3 } else { 10.0 * lambda };
        }
    }
    StateFit {
        state: start_state(&p),
        // Kept only when a later replay can start from it: with warm state fits off, an hour's
        // Jacobians (7200 windows × ~7 kB at 1 kHz) would be held to the end for nothing.
        cache: WARM_STATE_FITS.then_some(StateFitCache { p, jac }),
        resume: Some(run),
        simulations: simulations.get(),
        tangent_simulations: tangent_simulations.get(),
    }
}
