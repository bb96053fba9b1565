//! Levenberg-Marquardt on the simulation error, with the parameters the recording cannot
//! determine taken out rather than invented.
//!
//! In the solver's units u_i = p_i / s_i (s_i from [`Parameter::scale`]) it minimises
//! `S(u) = Σ r_k(u)²` with the finite-difference Jacobian J, steps from
//!
//! ```text
//! (JᵀJ + λ·diag(JᵀJ))·δ = −Jᵀr      (λ shrinks ×1/3 on success, grows ×4 on failure)
//! ```
//!
//! A parameter is **not identifiable** from the recording when
//! - moving it by its own size (one unit u) moves the prediction by less than
//!   `unexcited_rms_rad` RMS: the recording does not excite it (a joint that never moved, or a
//!   drive that was never commanded);
//! - it is (nearly) a linear combination of others: the correlation matrix of JᵀJ has an
//!   eigenvalue below `collinear_eigenvalue`, and it has the largest share of that direction;
//! - after the fit its relative standard error exceeds `identifiable_rel_std` (it keeps its
//!   least-squares value, with that error bar, in the fitted model: the model that predicts
//!   best), or its value is unphysical (a negative friction: put back to its start, and the
//!   rest fitted again).
//!
//! Unexcited and collinear parameters keep their nominal (or given) value: nothing is invented
//! for them.
//!
//! Bounds: friction, the breakaway's excess and the delay are ≥ 0, R and v_s > 0. A step that
//! would take a parameter at its bound further out leaves it there (it is taken out of that
//! step: an active set), and a parameter that ends at its bound is reported so ("at its bound":
//! a delay of 0 means none was seen). Differences are forward, or central where the prediction
//! is only piecewise smooth in the parameters (the `stiction` level: a stop or a reversal moving
//! from one RK4 stage to the next steps the prediction), one-sided above a bound.
//!
//! Standard errors: [`super::covariance`], over the parameters inside their bounds (one held at
//! a bound is fixed there, as in the active set). One whose column leaves JᵀJ exactly singular
//! after the fit is reported too uncertain (±∞) and the others keep their errors
//! ([`super::covariance::of_the_determined`]).

use dynamics::nalgebra::{DMatrix, DVector};

use super::covariance;
use super::identifiability::Identifiability;
use super::objective::Objective;
use super::parameter::Parameter;
use crate::least_squares::{self, normal_matrix};
use crate::replay::WarmStart;
use minibot_log::ModelParams;

/// How the Jacobian is differenced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Differences {
    /// `(r(u + h) − r(u))/h`: one replay per column.
    Forward,
    /// `(r(u + h) − r(u − h))/2h`: two replays per column, but an error of O(h²) and half the
    /// noise of a piecewise-smooth prediction.
    Central,
}

/// How the solver decides, with the defaults of [`SolverOptions::default`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverOptions {
    /// Levenberg-Marquardt iterations per pass. Default 25.
    pub max_iterations: usize,
    /// Largest relative standard error of an identifiable parameter. Default 0.015 (1.5 %):
    /// a 5 % error is then more than three standard errors.
    pub identifiable_rel_std: f64,
    /// A parameter whose unit change moves the prediction less than this RMS is unexcited, rad.
    /// Default 1e-4 rad (a twentieth of an encoder count of this leg).
    pub unexcited_rms_rad: f64,
    /// Correlation-matrix eigenvalue below which parameters count as collinear. Default 1e-6.
    pub collinear_eigenvalue: f64,
    /// Default forward.
    pub differences: Differences,
    /// The difference step in the solver's units (a fraction of each parameter's size).
    /// Default 1e-3: well above the state fit's 1e-9 convergence noise, small against the
    /// curvature of a prediction over a few tenths of a second.
    pub step_units: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            max_iterations: 25,
            identifiable_rel_std: 0.015,
            unexcited_rms_rad: 1e-4,
            collinear_eigenvalue: 1e-6,
            differences: Differences::Forward,
            step_units: 1e-3,
        }
    }
}

/// Why a parameter was or was not fitted.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    Fitted,
    /// Its unit change moves the prediction by this RMS only, rad.
    Unexcited {
        rms_rad: f64,
    },
    /// Nearly a combination of the other parameters.
    Collinear,
    /// Fitted, but its relative standard error was this large.
    Uncertain {
        rel_std: f64,
    },
    /// The data push it beyond its bound (e.g. a delay below 0): it stays at the bound.
    AtBound {
        value: f64,
    },
}

impl Status {
    pub fn identifiable(&self) -> bool {
        matches!(self, Status::Fitted)
    }

    /// Whether the value in the fitted model is the data's (fitted, possibly too uncertain, or
    /// held at its bound by them) rather than the start's.
    pub fn estimated(&self) -> bool {
        matches!(
            self,
            Status::Fitted | Status::Uncertain { .. } | Status::AtBound { .. }
        )
    }

    pub fn describe(&self) -> String {
        match self {
            Status::Fitted => "fitted".into(),
            Status::Unexcited { rms_rad } => format!(
                "not excited by this recording (a 100 % change moves the prediction {rms_rad:.1e} rad RMS)"
            ),
            Status::Collinear => "not separable from the other parameters in this recording".into(),
            Status::Uncertain { rel_std } => format!(
                "too uncertain (±{:.1} %): least-squares value kept, not to be trusted",
                100.0 * rel_std
            ),
            Status::AtBound { value } => {
                format!("at its bound {value:e}: the data would take it beyond")
            }
        }
    }
}

/// One parameter's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    pub parameter: Parameter,
    /// The value the fit started from (the file's nominal one, or `--params`).
    pub start: f64,
    /// The value in the fitted model: the estimate when fitted, too uncertain or at its bound,
    /// else `start`.
    pub value: f64,
    /// One standard error of `value` (NaN when it was not estimated).
    pub std: f64,
    pub status: Status,
}

/// The fit's result.
#[derive(Debug, Clone)]
pub struct Solution {
    pub estimates: Vec<Estimate>,
    /// The start with every estimated parameter at its fitted value.
    pub params: ModelParams,
    /// k-step RMSE over all joints before and after, rad.
    pub rms_start_rad: f64,
    pub rms_fitted_rad: f64,
    /// Levenberg-Marquardt iterations over all passes.
    pub iterations: usize,
    /// The condition and trade-offs at the start, before solving (every parameter that is not
    /// unexcited), and of the estimated ones after.
    pub before: Option<Identifiability>,
    pub after: Option<Identifiability>,
}

/// One replay of the recording at a point.
struct Evaluation {
    r: Vec<f64>,
    s: f64,
    warm: WarmStart,
}

struct Problem<'a> {
    objective: &'a Objective,
    start: ModelParams,
    parameters: Vec<Parameter>,
    scales: Vec<f64>,
    /// Lower bounds in the solver's units.
    lower: Vec<f64>,
    differences: Differences,
    step: f64,
}

impl Problem<'_> {
    fn params_at(&self, u: &[f64]) -> ModelParams {
        let mut p = self.start;
        for (i, par) in self.parameters.iter().enumerate() {
            par.set(&mut p, u[i] * self.scales[i]);
        }
        p
    }

    /// Residuals, their sum of squares and the replay's warm start (its state fits started
    /// from `warm`), or `None` when the prediction is not finite.
    fn evaluate(&self, u: &[f64], warm: Option<&WarmStart>) -> Option<Evaluation> {
        let (r, warm) = self.objective.residuals_warm(&self.params_at(u), warm);
        let s: f64 = r.iter().map(|x| x * x).sum();
        s.is_finite().then_some(Evaluation { r, s, warm })
    }

    /// Columns ∂r/∂u_i for the `free` parameters, in parallel (each column is a replay of the
    /// whole recording, two when central), their state fits started from `warm` (u's).
    fn jacobian(
        &self,
        u: &[f64],
        r0: &[f64],
        free: &[usize],
        warm: Option<&WarmStart>,
    ) -> Vec<Vec<f64>> {
        let h = self.step;
        let eval = |ui: &[f64]| self.evaluate(ui, warm).map(|e| e.r);
        match self.differences {
            Differences::Forward => {
                least_squares::jacobian_columns_parallel(free, u, r0, |_, _| h, eval)
            }
            Differences::Central => least_squares::central_columns_parallel(
                free,
                u,
                r0,
                h,
                |c| u[c] - h >= self.lower[c],
                eval,
            ),
        }
    }

    /// One damped Gauss-Newton step for the `free` parameters, those at their bound that it
    /// would push further out taken out of it (and left where they are).
    fn step(
        &self,
        u: &[f64],
        a: &DMatrix<f64>,
        g: &DVector<f64>,
        free: &[usize],
        lambda: f64,
    ) -> Option<Vec<f64>> {
        let mut active: Vec<bool> = vec![true; free.len()];
        for _ in 0..=free.len() {
            let idx: Vec<usize> = (0..free.len()).filter(|&k| active[k]).collect();
            let mut trial = u.to_vec();
            if idx.is_empty() {
                return Some(trial);
            }
            let m = DMatrix::from_fn(idx.len(), idx.len(), |x, y| {
                let v = a[(idx[x], idx[y])];
                if x == y { v + lambda * v.max(1e-12) } else { v }
            });
            let rhs = DVector::from_fn(idx.len(), |x, _| -g[idx[x]]);
            let delta = m.lu().solve(&rhs)?;
            let mut blocked = false;
            for (x, &k) in idx.iter().enumerate() {
                let i = free[k];
                let to = u[i] + delta[x];
                if to < self.lower[i] {
                    if u[i] <= self.lower[i] {
                        // At the bound and pushed out: not moved by this step.
                        active[k] = false;
                        blocked = true;
                    }
                    trial[i] = self.lower[i];
                } else {
                    trial[i] = to;
                }
            }
            if !blocked {
                return Some(trial);
            }
        }
        None
    }
}

/// Runs the fit from `start`, estimating `parameters`.
pub fn solve(
    objective: &Objective,
    start: &ModelParams,
    parameters: Vec<Parameter>,
    options: &SolverOptions,
) -> Solution {
    let scales: Vec<f64> = parameters.iter().map(|p| p.scale(start)).collect();
    // Friction and delay may be 0; R and v_s stay above it, at a thousandth of their unit.
    let lower: Vec<f64> = parameters
        .iter()
        .map(|p| if p.admissible(0.0) { 0.0 } else { 1e-3 })
        .collect();
    let problem = Problem {
        objective,
        start: *start,
        parameters,
        scales,
        lower,
        differences: options.differences,
        step: options.step_units,
    };
    let n = objective.len().max(1) as f64;
    let p_count = problem.parameters.len();
    let u_start: Vec<f64> = (0..p_count)
        .map(|i| (problem.parameters[i].get(start) / problem.scales[i]).max(problem.lower[i]))
        .collect();
    let mut status: Vec<Option<Status>> = vec![None; p_count];
    let mut u = u_start.clone();
    let start_eval = problem.evaluate(&u, None);
    let rms_start_rad = start_eval.as_ref().map_or(f64::NAN, |e| (e.s / n).sqrt());
    let r_start = start_eval
        .as_ref()
        .map_or_else(|| vec![f64::NAN; objective.len()], |e| e.r.clone());
    let mut iterations = 0;

    // Unexcited parameters, from the Jacobian at the start.
    let all: Vec<usize> = (0..p_count).collect();
    let jac0 = problem.jacobian(&u, &r_start, &all, start_eval.as_ref().map(|e| &e.warm));
    for (i, col) in jac0.iter().enumerate() {
        let rms = (col.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
        if !(rms >= options.unexcited_rms_rad) {
            status[i] = Some(Status::Unexcited { rms_rad: rms });
        }
    }
    let excited: Vec<usize> = (0..p_count).filter(|&i| status[i].is_none()).collect();
    let before = Identifiability::before_solving(
        &excited
            .iter()
            .map(|&i| problem.parameters[i])
            .collect::<Vec<_>>(),
        &excited.iter().map(|&i| jac0[i].clone()).collect::<Vec<_>>(),
    );
    // Collinear ones: drop the largest share of each near-null direction, one at a time.
    loop {
        let free: Vec<usize> = (0..p_count).filter(|&i| status[i].is_none()).collect();
        if free.is_empty() {
            break;
        }
        let cols: Vec<Vec<f64>> = free.iter().map(|&i| jac0[i].clone()).collect();
        let (worst, lambda_min) = least_squares::weakest_direction(&cols).expect("non-empty");
        if lambda_min >= options.collinear_eigenvalue {
            break;
        }
        status[free[worst]] = Some(Status::Collinear);
    }

    // Fit. A parameter that comes out too uncertain keeps its least-squares value (the model
    // that predicts best) but is reported as not identifiable; one that ends at its bound is
    // reported so.
    let free: Vec<usize> = (0..p_count).filter(|&i| status[i].is_none()).collect();
    let mut final_std = vec![f64::NAN; p_count];
    let mut after = None;
    if !free.is_empty() {
        let (u_fit, its) = levenberg_marquardt(&problem, u.clone(), &free, options.max_iterations);
        u = u_fit;
        iterations += its;
        if let Some(Evaluation { r, s, warm }) = problem.evaluate(&u, None) {
            // A parameter held at its bound is not free (the active set): the others' errors
            // are those of the problem with it fixed, and it has none of its own.
            for &i in &free {
                if u[i] <= problem.lower[i] {
                    let value = u[i] * problem.scales[i];
                    status[i] = Some(Status::AtBound { value });
                }
            }
            let interior: Vec<usize> = free
                .iter()
                .copied()
                .filter(|&i| status[i].is_none())
                .collect();
            let jac = problem.jacobian(&u, &r, &interior, Some(&warm));
            let windows = objective.windows();
            let (determined, covariance) = covariance::of_the_determined(&jac, &r, s, &windows);
            let mut std = vec![f64::INFINITY; interior.len()];
            if let Some(c) = &covariance {
                for (k, e) in determined.iter().zip(c.standard_errors()) {
                    std[*k] = e;
                }
                let pars: Vec<Parameter> = determined
                    .iter()
                    .map(|&k| problem.parameters[interior[k]])
                    .collect();
                let cols: Vec<Vec<f64>> = determined.iter().map(|&k| jac[k].clone()).collect();
                after = Some(Identifiability::new(&pars, &cols, c));
            }
            for (k, &i) in interior.iter().enumerate() {
                final_std[i] = std[k] * problem.scales[i];
                log::debug!(
                    "{} = {:.5e} ± {:.2e}",
                    problem.parameters[i].key(),
                    u[i] * problem.scales[i],
                    final_std[i]
                );
                let rel = std[k] / u[i].abs();
                if !(rel <= options.identifiable_rel_std) {
                    status[i] = Some(Status::Uncertain { rel_std: rel });
                }
            }
        }
    }
    let params = problem.params_at(&u);
    let rms_fitted_rad = problem
        .evaluate(&u, None)
        .map_or(f64::NAN, |e| (e.s / n).sqrt());
    let estimates = (0..p_count)
        .map(|i| {
            let st = status[i].clone().unwrap_or(Status::Fitted);
            Estimate {
                parameter: problem.parameters[i],
                start: u_start[i] * problem.scales[i],
                value: u[i] * problem.scales[i],
                std: if st.estimated() {
                    final_std[i]
                } else {
                    f64::NAN
                },
                status: st,
            }
        })
        .collect();
    Solution {
        estimates,
        params,
        rms_start_rad,
        rms_fitted_rad,
        iterations,
        before,
        after,
    }
}

/// Minimises over the `free` coordinates of `u`; returns the solution and the iterations used.
fn levenberg_marquardt(
    problem: &Problem<'_>,
    mut u: Vec<f64>,
    free: &[usize],
    max_iterations: usize,
) -> (Vec<f64>, usize) {
    let Some(mut at) = problem.evaluate(&u, None) else {
        return (u, 0);
    };
    let mut lambda = 1e-3;
    let mut iterations = 0;
    'outer: while iterations < max_iterations {
        iterations += 1;
        let jac = problem.jacobian(&u, &at.r, free, Some(&at.warm));
        let a = normal_matrix(&jac);
        let g = least_squares::gradient(&jac, &at.r);
        // Up to eight tries of growing damping before giving up on this Jacobian.
        for _ in 0..8 {
            let Some(trial) = problem.step(&u, &a, &g, free, lambda) else {
                lambda *= 4.0;
                continue;
            };
            let moved = free
                .iter()
                .map(|&i| (trial[i] - u[i]).abs())
                .fold(0.0, f64::max);
            match problem.evaluate(&trial, Some(&at.warm)) {
                Some(next) if next.s < at.s => {
                    let gain = (at.s - next.s) / at.s;
                    log::info!(
                        "fit iteration {iterations}: k-step RMS {:.4e} rad (λ = {lambda:.1e})",
                        (next.s / next.r.len().max(1) as f64).sqrt()
                    );
                    u = trial;
                    at = next;
                    lambda = (lambda / 3.0).max(1e-9);
                    // Converged: the step no longer changes anything that matters.
                    if moved < 1e-6 || gain < 1e-7 {
                        break 'outer;
                    }
                    continue 'outer;
                }
                _ => lambda *= 4.0,
            }
        }
        break;
    }
    (u, iterations)
}
