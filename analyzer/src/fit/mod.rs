//! System identification: the drive and friction parameters of each joint, fitted to a recording.
//!
//! - [`parameter`]: what is fitted and why those (the identifiability argument).
//! - [`objective`]: the k-step-ahead simulation error that is minimised.
//! - [`solver`]: Levenberg-Marquardt, and the parameters left out as not identifiable from this
//!   recording.
//! - [`covariance`]: the standard errors.
//! - [`params_file`]: the fitted model written in the `--params` key space.
//! - [`summary`]: the estimates for people and for machines.
//!
//! See `docs/sysid.md`.

pub mod covariance;
pub mod identifiability;
pub mod ladder;
pub mod ladder_report;
pub mod objective;
pub mod parameter;
pub mod params_file;
pub mod solver;
pub mod summary;
pub mod validation;

use dynamics::FrictionModel;
use minibot_log::ModelParams;
use objective::Objective;
use parameter::ParameterSet;
use solver::{Differences, Solution, SolverOptions};

use crate::replay_data::ReplayData;

/// How to fit, with the defaults of the `analyzer fit` command line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Restart interval of the k-step prediction that is fitted, s. Default 0.25 s: long enough
    /// for friction and inertia to show, short enough that a wrong start stays in the basin.
    pub horizon_secs: f64,
    /// Measurements fitting each restart's velocity, s. Default 0.05 s (`analyzer fit` takes
    /// 0.1 s for a fit of `coulomb_viscous` alone: `commands/fit.rs`).
    pub state_fit_secs: f64,
    /// Estimate the actuation delay (else it keeps the start's). Default yes.
    pub delay: bool,
    pub solver: SolverOptions,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            horizon_secs: 0.25,
            state_fit_secs: 0.05,
            delay: true,
            solver: SolverOptions::default(),
        }
    }
}

/// The start of a friction level's fit: `start` with every joint at `level`; a joint that had
/// no breakaway above Coulomb starts with one of 20 % of its dry friction (the motor's and the
/// joint's) at the levels that have it.
pub fn start_at_level(start: &ModelParams, level: FrictionModel) -> ModelParams {
    let mut p = *start;
    for a in &mut p.actuators {
        let f = &mut a.friction;
        f.model = level;
        if level != FrictionModel::CoulombViscous && f.breakaway_nm <= f.coulomb_nm {
            f.breakaway_nm = f.coulomb_nm + 0.2 * (a.motor.no_load_friction_nm() + f.coulomb_nm);
        }
    }
    p
}

/// Fits every joint's R, V_0, τ_c, b and J_m (and at `stribeck`/`stiction` its breakaway excess
/// and Stribeck velocity), and the delay, to `data` at friction `level`, starting from (and
/// keeping everything else of) `start`.
pub fn fit_level(
    data: &ReplayData,
    start: &ModelParams,
    level: FrictionModel,
    options: &FitOptions,
) -> Solution {
    let objective = Objective::new(data.clone(), options.horizon_secs, options.state_fit_secs);
    let mut solver = options.solver;
    if level == FrictionModel::Stiction {
        // Piecewise smooth in the parameters (dynamics' notes): central differences with a
        // relative step of a few 1e-3.
        solver.differences = Differences::Central;
        solver.step_units = solver.step_units.max(3e-3);
    }
    let set = ParameterSet {
        level,
        delay: options.delay,
    };
    solver::solve(
        &objective,
        &start_at_level(start, level),
        set.parameters(),
        &solver,
    )
}
