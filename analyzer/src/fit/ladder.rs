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
//! quantities at every level; only the friction grows), so they converge in a few iterations,
//! and, unless `single_start`, also from the given parameters; the start that fits the
//! estimation data better (the lower fitted RMS) is kept. The breakaway levels' objective is
//! rough (a breakaway tick moves with a parameter) and the first level's drive parameters are
//! biased by the friction it lacks: on the sim leg with stiction (test_fit) the first level's
//! start stopped at a fitted RMS of 6.93e-4 rad, validating at 5.2e-3, where the given
//! parameters' start reached 5.68e-4, validating at 9.7e-4 (docs/sysid.md).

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
    /// Fit the levels after the first from the first's solution only (less than half the time
    /// of a ladder); default false: from the given parameters as well (module doc).
    pub single_start: bool,
}

impl Default for LadderOptions {
    fn default() -> Self {
        Self {
            fit: FitOptions::default(),
            levels: FrictionModel::ALL.to_vec(),
            validation_horizon_secs: 0.5,
            tolerance: 0.05,
            single_start: false,
        }
    }
}

/// Where a level's fit started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelStart {
    /// The parameters the ladder was given (the file's, with `--params` over them).
    Given,
    /// The first level's solution.
    FirstLevel,
}

impl LevelStart {
    pub fn name(self) -> &'static str {
        match self {
            LevelStart::Given => "given",
            LevelStart::FirstLevel => "first_level",
        }
    }
}

/// One level: its fit and its validation.
#[derive(Debug, Clone)]
pub struct Level {
    pub level: FrictionModel,
    pub solution: Solution,
    pub validation: Validation,
    /// The start the solution came from.
    pub start: LevelStart,
    /// The fitted RMS (rad) from the other start, when both were tried.
    pub other_start_rms_rad: Option<f64>,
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
        log::info!("fitting friction level {level}");
        progress(Progress::Fitting {
            level,
            index,
            count,
        });
        let began = std::time::Instant::now();
        // The first level starts from `start`; the others from the first's solution and,
        // unless asked not to, from `start` too (the module doc).
        let (solution, from, other_start_rms_rad) = match levels.first() {
            None => (
                fit_level(estimation, start, level, &options.fit),
                LevelStart::Given,
                None,
            ),
            Some(first) => {
                let chained = fit_level(estimation, &first.solution.params, level, &options.fit);
                if options.single_start {
                    (chained, LevelStart::FirstLevel, None)
                } else {
                    let given = fit_level(estimation, start, level, &options.fit);
                    log::info!(
                        "{level}: fitted RMS {:.4e} rad from the first level's solution, \
                         {:.4e} rad from the given parameters",
                        chained.rms_fitted_rad,
                        given.rms_fitted_rad
                    );
                    if fits_better(given.rms_fitted_rad, chained.rms_fitted_rad) {
                        let other = chained.rms_fitted_rad;
                        (given, LevelStart::Given, Some(other))
                    } else {
                        let other = given.rms_fitted_rad;
                        (chained, LevelStart::FirstLevel, Some(other))
                    }
                }
            }
        };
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
            start: from,
            other_start_rms_rad,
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

/// Whether a fitted RMS `a` is better than `b`: lower, or finite where `b` is not (a fit whose
/// prediction failed). Ties keep `b`.
fn fits_better(a: f64, b: f64) -> bool {
    a < b || (a.is_finite() && !b.is_finite())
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
            count_rad: [2.0 * std::f64::consts::PI / 6400.0; minibot_log::JOINT_COUNT],
            joint_names: std::array::from_fn(|j| format!("joint{j}")),
        }
    }

    /// The nominal leg as the start, and a two-level ladder of at most `iterations` each.
    fn nominal_two_levels(iterations: usize) -> (ModelParams, LadderOptions) {
        use dynamics::{JointActuator, LegParams};
        let start = ModelParams {
            leg: LegParams::si(),
            actuators: [JointActuator::default(); minibot_log::JOINT_COUNT],
            delay_s: 0.0,
        };
        let mut options = LadderOptions {
            levels: vec![FrictionModel::CoulombViscous, FrictionModel::Stribeck],
            ..LadderOptions::default()
        };
        options.fit.solver.max_iterations = iterations;
        (start, options)
    }

    #[test]
    fn progress_is_told_before_and_after_each_level_in_order() {
        let data = short_recording();
        let (start, options) = nominal_two_levels(1);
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

    #[test]
    fn a_level_after_the_first_keeps_the_start_that_fits_better() {
        assert!(fits_better(1.0, 2.0));
        assert!(!fits_better(2.0, 1.0));
        assert!(
            !fits_better(1.0, 1.0),
            "a tie keeps the first level's start"
        );
        assert!(fits_better(1.0, f64::NAN));
        assert!(!fits_better(f64::NAN, 1.0));

        let data = short_recording();
        let (start, mut options) = nominal_two_levels(2);
        let both = run(&data, &data, &start, &options, &mut |_| {});
        assert_eq!(both.levels[0].start, LevelStart::Given);
        assert_eq!(both.levels[0].other_start_rms_rad, None);
        let second = &both.levels[1];
        let other = second.other_start_rms_rad.expect("both starts tried");
        assert!(second.solution.rms_fitted_rad <= other, "{second:?}");
        // The kept fit is the one the start it names gives on its own.
        let from = match second.start {
            LevelStart::Given => start,
            LevelStart::FirstLevel => both.levels[0].solution.params,
        };
        let alone = fit_level(&data, &from, FrictionModel::Stribeck, &options.fit);
        assert_eq!(alone.rms_fitted_rad, second.solution.rms_fitted_rad);

        options.single_start = true;
        let single = run(&data, &data, &start, &options, &mut |_| {});
        assert_eq!(single.levels[1].start, LevelStart::FirstLevel);
        assert_eq!(single.levels[1].other_start_rms_rad, None);
    }

    /// Regression: the whole recording's refit of the chosen level (`analyzer fit` without
    /// `--validate`) once replaced the level's own fit, so the report set its RMS over the whole
    /// recording beside the other start's over the first part, and the kept start could look
    /// the worse one (MuJoCo draw 12: 5.335e-4 kept against 5.328e-4).
    #[test]
    fn the_report_compares_the_starts_on_the_estimation_data_and_gives_the_refit_apart() {
        let data = short_recording();
        let estimation = data.slice(0..120);
        let (start, options) = nominal_two_levels(2);
        let ladder = run(
            &estimation,
            &data.slice(120..200),
            &start,
            &options,
            &mut |_| {},
        );
        let chosen = ladder.chosen();
        let refit = fit_level(&data, &chosen.solution.params, chosen.level, &options.fit);
        assert_ne!(refit.rms_fitted_rad, chosen.solution.rms_fitted_rad);
        let json = super::super::ladder_report::to_json(&ladder, Some(&refit), "the tail");
        for (level, row) in ladder.levels.iter().zip(json["levels"].as_array().unwrap()) {
            assert_eq!(
                row["fitted_rms_rad"], level.solution.rms_fitted_rad,
                "{row}"
            );
            if let Some(other) = row["other_start_fitted_rms_rad"].as_f64() {
                assert!(row["fitted_rms_rad"].as_f64().unwrap() <= other, "{row}");
            }
        }
        let whole = &json["refit_whole_recording"];
        assert_eq!(whole["fitted_rms_rad"], refit.rms_fitted_rad, "{json}");
        assert_eq!(whole["iterations"], refit.iterations, "{json}");
        let none = super::super::ladder_report::to_json(&ladder, None, "another recording");
        assert!(none["refit_whole_recording"].is_null(), "{none}");
        let mut table = Vec::new();
        super::super::ladder_report::print(&mut table, &ladder, Some(&refit), "the tail").unwrap();
        let table = String::from_utf8(table).unwrap();
        assert!(
            table.contains("fitted again to the whole recording"),
            "{table}"
        );
    }
}
