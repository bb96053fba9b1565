//! Choosing the friction model by validation: fit each level of the ladder (Coulomb and
//! viscous, then Stribeck, then stiction) to the estimation data, score each on validation data it never saw,
//! and keep the simplest level whose validation k-step RMSE is within a tolerance of the best.
//!
//! ```text
//! best   = min over levels of RMSE_val(level)
//! chosen = first level, simplest first, with RMSE_val(level) ≤ (1 + tolerance)·best
//! ```
//!
//! The levels after the first start from its solution (the drive parameters are the same
//! quantities at every level; only the friction grows), so they converge in a few iterations.

use dynamics::FrictionModel;
use minibot_log::ModelParams;

use super::solver::Solution;
use super::validation::{self, Validation};
use super::{FitOptions, fit_level};
use crate::replay_data::ReplayData;

/// What the ladder compares, with the defaults of the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct LadderOptions {
    pub fit: FitOptions,
    /// The levels to try, simplest first. Default all three.
    pub levels: Vec<FrictionModel>,
    /// Restart interval of the validation's k-step prediction, s. Default 0.5 s, the
    /// analyzer's.
    pub validation_horizon_secs: f64,
    /// A level within this fraction of the best validation RMSE is as good. Default 0.05.
    pub tolerance: f64,
}

impl Default for LadderOptions {
    fn default() -> Self {
        Self {
            fit: FitOptions::default(),
            levels: FrictionModel::ALL.to_vec(),
            validation_horizon_secs: 0.5,
            tolerance: 0.05,
        }
    }
}

/// One level: its fit and its validation.
#[derive(Debug, Clone)]
pub struct Level {
    pub level: FrictionModel,
    pub solution: Solution,
    pub validation: Validation,
}

/// Every level tried, and the one chosen.
#[derive(Debug, Clone)]
pub struct Ladder {
    pub levels: Vec<Level>,
    pub chosen: usize,
    pub tolerance: f64,
}

impl Ladder {
    pub fn chosen(&self) -> &Level {
        &self.levels[self.chosen]
    }

    /// The best validation RMSE of any level, rad.
    pub fn best_rmse_rad(&self) -> f64 {
        self.levels
            .iter()
            .map(|l| l.validation.scores.overall_rmse_rad)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Where the ladder is, for a progress display (a fit of a 30 s recording at `stiction` takes
/// minutes).
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// Level `index` (0-based) of `count` is being fitted.
    Fitting {
        level: FrictionModel,
        index: usize,
        count: usize,
    },
    /// That level is fitted and scored, after `elapsed_secs` of fitting and validation.
    Fitted { level: &'a Level, elapsed_secs: f64 },
}

/// Fits every level of `options.levels` to `estimation` from `start`, scores each on
/// `validation`, and chooses; tells `progress` before and after each level.
pub fn run(
    estimation: &ReplayData,
    validation: &ReplayData,
    start: &ModelParams,
    options: &LadderOptions,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Ladder {
    let mut levels: Vec<Level> = Vec::new();
    let count = options.levels.len();
    for (index, &level) in options.levels.iter().enumerate() {
        // The first level starts from `start`; the others from the first's solution.
        let from = levels.first().map_or(*start, |l| l.solution.params);
        log::info!("fitting friction level {level}");
        progress(Progress::Fitting {
            level,
            index,
            count,
        });
        let began = std::time::Instant::now();
        let solution = fit_level(estimation, &from, level, &options.fit);
        let scored = validation::validate(
            validation,
            &solution.params,
            options.validation_horizon_secs,
            options.fit.state_fit_secs,
        );
        log::info!(
            "{level}: validation k-step RMSE {:.4e} rad",
            scored.scores.overall_rmse_rad
        );
        levels.push(Level {
            level,
            solution,
            validation: scored,
        });
        progress(Progress::Fitted {
            level: levels.last().expect("just pushed"),
            elapsed_secs: began.elapsed().as_secs_f64(),
        });
    }
    let chosen = choose(
        &levels
            .iter()
            .map(|l| l.validation.scores.overall_rmse_rad)
            .collect::<Vec<_>>(),
        options.tolerance,
    );
    Ladder {
        levels,
        chosen,
        tolerance: options.tolerance,
    }
}

/// The first (simplest) index whose score is within `tolerance` of the best; a level whose
/// prediction failed (NaN) is never chosen unless all did.
pub fn choose(rmse: &[f64], tolerance: f64) -> usize {
    let best = rmse
        .iter()
        .copied()
        .filter(|r| r.is_finite())
        .fold(f64::INFINITY, f64::min);
    rmse.iter()
        .position(|&r| r <= (1.0 + tolerance) * best)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_simplest_level_within_the_tolerance_wins() {
        assert_eq!(choose(&[1.0, 0.5, 0.49], 0.05), 1);
        assert_eq!(choose(&[0.5, 0.49, 0.48], 0.05), 0);
        assert_eq!(choose(&[1.0, 0.9, 0.5], 0.05), 2);
        assert_eq!(choose(&[f64::NAN, 0.9, 0.5], 0.05), 2);
        assert_eq!(choose(&[f64::NAN, f64::NAN], 0.05), 0);
    }

    /// 0.4 s of a leg at 500 Hz under a duty step on the knee, measured at rest: enough for
    /// a fit to run.
    fn short_recording() -> ReplayData {
        let n = 200;
        let t: Vec<f64> = (0..n).map(|k| k as f64 / 500.0).collect();
        ReplayData {
            hold_times_secs: t.clone(),
            sample_times_secs: std::array::from_fn(|_| t.clone()),
            duty: [vec![0.0; n], vec![0.0; n], vec![0.3; n]],
            measured_q_rad: std::array::from_fn(|_| vec![0.0; n]),
            loop_rate_hz: 500.0,
            joint_names: std::array::from_fn(|j| format!("joint{j}")),
        }
    }

    #[test]
    fn progress_is_told_before_and_after_each_level_in_order() {
        use dynamics::{JointActuator, LegParams};
        let data = short_recording();
        let start = ModelParams {
            leg: LegParams::si(),
            actuators: [JointActuator::default(); minibot_log::JOINT_COUNT],
            delay_s: 0.0,
        };
        let mut options = LadderOptions {
            levels: vec![FrictionModel::CoulombViscous, FrictionModel::Stribeck],
            ..LadderOptions::default()
        };
        options.fit.solver.max_iterations = 1;
        let mut told = Vec::new();
        let ladder = run(&data, &data, &start, &options, &mut |p| {
            told.push(match p {
                Progress::Fitting {
                    level,
                    index,
                    count,
                } => format!("fitting {level} {index}/{count}"),
                Progress::Fitted {
                    level,
                    elapsed_secs,
                } => {
                    assert!(elapsed_secs >= 0.0);
                    format!("fitted {} {}", level.level, level.solution.iterations)
                }
            })
        });
        let its: Vec<usize> = ladder
            .levels
            .iter()
            .map(|l| l.solution.iterations)
            .collect();
        assert_eq!(
            told,
            [
                "fitting coulomb_viscous 0/2".to_string(),
                format!("fitted coulomb_viscous {}", its[0]),
                "fitting stribeck 1/2".to_string(),
                format!("fitted stribeck {}", its[1]),
            ]
        );
    }
}
