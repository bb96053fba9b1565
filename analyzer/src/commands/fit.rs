//! `analyzer fit run.mcap --out params.toml`: estimate each joint's drive and friction
//! parameters and the actuation delay from a recording, choose the friction model by
//! validation, and write them where `analyzer --params` reads them.

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use dynamics::FrictionModel;
use minibot_log::{META_ROBOT, META_SIM_TRUTH};

use crate::Outcome;
use crate::fit::ladder::{self, LadderOptions};
use crate::fit::{FitOptions, fit_level, ladder_report, params_file, summary};
use crate::replay_data::ReplayData;
use crate::report;
use minibot_log::ModelParams;
use minibot_log::{ReadOptions, Recording};

/// Which friction levels to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionChoice {
    /// The ladder: every level, chosen by validation.
    Auto,
    /// This level only.
    Level(FrictionModel),
}

fn parse_friction(text: &str) -> Result<FrictionChoice, String> {
    if text == "auto" {
        return Ok(FrictionChoice::Auto);
    }
    text.parse::<FrictionModel>()
        .map(FrictionChoice::Level)
        .map_err(|e| format!("{e} (or `auto`)"))
}

#[derive(Debug, Args)]
pub struct FitArgs {
    /// The recording to fit to (best from `recorder --profile sysid`).
    pub input: PathBuf,

    /// Where to write the fitted parameters (TOML, for `analyzer RUN.mcap --params FILE`).
    #[arg(long, value_name = "FILE.toml")]
    pub out: PathBuf,

    /// Values to take as given, laid over the file's nominal ones, e.g. the weighed link masses
    /// (`[leg] m2_kg = 0.37`) or the drive's current limit (`[joint0.driver] current_limit_a =
    /// "none"`). The fit starts from them and keeps every parameter it does not fit.
    #[arg(long, value_name = "FILE.toml")]
    pub params: Option<PathBuf>,

    /// The friction model: `auto` fits every level of the ladder (coulomb_viscous, stribeck,
    /// stiction) and keeps the simplest whose validation error is within --level-tolerance of
    /// the best; a level's name fits that one alone. Default coulomb_viscous: on a recording
    /// with no command the ladder still picks `stribeck` and calls a rotor inertia identified
    /// that is 6 % off (docs/sysid.md); give `auto` for a real leg's sysid recording.
    #[arg(long, value_name = "LEVEL", default_value = "coulomb_viscous", value_parser = parse_friction)]
    pub friction: FrictionChoice,

    /// Score the levels on this recording of the same leg (never fitted to). Without it, the
    /// fit sees the first part of the recording and is scored on the rest (--holdout), and the
    /// chosen level is then fitted to all of it.
    #[arg(long, value_name = "OTHER.mcap")]
    pub validate: Option<PathBuf>,

    /// Without --validate: the fraction of the recording, at its end, held out for validation.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.25)]
    pub holdout: f64,

    /// A level whose validation k-step RMSE is within this fraction of the best counts as good
    /// as the best (the simplest such level is chosen).
    #[arg(long, value_name = "FRACTION", default_value_t = LadderOptions::default().tolerance)]
    pub level_tolerance: f64,

    /// With `--friction auto`: fit the levels after the first from the first level's solution
    /// only (less than half the time). By default each is also fitted from the starting parameters
    /// (the file's, with --params over them), and the start that fits better is kept.
    #[arg(long)]
    pub single_start: bool,

    /// Keep the actuation delay `delay_s` at its starting value (the file's or --params')
    /// instead of estimating it with the other parameters (docs/sysid.md).
    #[arg(long)]
    pub no_delay: bool,

    /// Restart interval of the k-step prediction that is fitted, s.
    #[arg(long, value_name = "SECS", default_value_t = FitOptions::default().horizon_secs)]
    pub horizon: f64,

    /// Restart interval of the k-step prediction the validation scores, s.
    #[arg(long, value_name = "SECS", default_value_t = LadderOptions::default().validation_horizon_secs)]
    pub validation_horizon: f64,

    /// Measurements fitting the velocity at each restart, s (0: no fit, each restart starts at
    /// rest at the readings).
    /// Default 0.1 with `--friction coulomb_viscous` (the default), else 0.05 (docs/sysid.md).
    #[arg(long, value_name = "SECS")]
    pub state_fit: Option<f64>,

    /// Largest relative standard error of a parameter reported as identifiable.
    #[arg(long, value_name = "FRACTION", default_value_t = FitOptions::default().solver.identifiable_rel_std)]
    pub max_rel_std: f64,

    /// Levenberg-Marquardt iterations per friction level (each one a Jacobian: one replay per
    /// parameter, two at `stiction`).
    #[arg(long, value_name = "N", default_value_t = FitOptions::default().solver.max_iterations)]
    pub max_iterations: usize,

    /// Print the estimates as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A spinner with the level being fitted and a line per level fitted, on a terminal only
/// (silent in pipes and CI, like `analyzer RUN.mcap`'s): a ladder fit takes minutes.
struct ProgressDisplay {
    bar: Option<indicatif::ProgressBar>,
}

impl ProgressDisplay {
    fn on_a_terminal() -> Self {
        Self {
            bar: super::spinner_on_a_terminal(),
        }
    }

    fn show(&self, progress: ladder::Progress<'_>) {
        match progress {
            ladder::Progress::Fitting { .. } => self.message(progress_line(progress)),
            ladder::Progress::Fitted { .. } => {
                if let Some(bar) = &self.bar {
                    bar.println(progress_line(progress));
                }
            }
        }
    }

    fn message(&self, text: String) {
        if let Some(bar) = &self.bar {
            bar.set_message(text);
        }
    }

    fn done(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// What the display says at each step of the ladder.
fn progress_line(progress: ladder::Progress<'_>) -> String {
    match progress {
        ladder::Progress::Fitting {
            level,
            index,
            count,
        } => format!("fitting friction level {level} ({} of {count})", index + 1),
        ladder::Progress::Fitted {
            level,
            elapsed_secs,
        } => format!(
            "{}: fitted RMS {:.3e} rad in {} iterations, validation RMSE {:.3e} rad ({elapsed_secs:.1} s)",
            level.level,
            level.solution.rms_fitted_rad,
            level.solution.iterations,
            level.validation.scores.overall_rmse_rad
        ),
    }
}

/// Where the validation data came from, in words.
fn describe_validation(args: &FitArgs, data: &ReplayData, split_secs: f64) -> String {
    match &args.validate {
        Some(path) => format!("{} (another recording)", path.display()),
        None => format!(
            "the last {:.1} s of {} (held out; the fit saw the first {split_secs:.1} s)",
            data.duration_secs() - split_secs,
            args.input.display()
        ),
    }
}

/// `--state-fit` when not given. The restart velocity, fitted from 2 mrad counts, is an error in
/// the variables: a model that damps it away faster predicts each window better, so over the
/// analyzer's 0.05 s the fit leaned to a low R, a high V_0 and a low viscous friction. Over
/// 0.1 s that velocity's variance is an eighth (∝ 1/T³): on ten sim-leg seeds no test uses, 30 s
/// of `sysid` at the duty limit then identified 12–15 of the 15 drive parameters instead of
/// 10–13. Not with breakaway friction: on the sim leg with stiction (tests/plant/test_fit.py,
/// `--friction auto`) 0.1 s let the fit wander to a model 5× worse on the validation recording
/// (3 of 15 identified), so the ladder and the breakaway levels keep 0.05 s.
fn default_state_fit_secs(friction: FrictionChoice) -> f64 {
    match friction {
        FrictionChoice::Level(FrictionModel::CoulombViscous) => 0.1,
        _ => FitOptions::default().state_fit_secs,
    }
}

pub fn run(args: &FitArgs, out: &mut impl Write) -> Result<Outcome> {
    let state_fit_secs = args
        .state_fit
        .unwrap_or_else(|| default_state_fit_secs(args.friction));
    super::check_prediction_window(args.horizon, state_fit_secs)?;
    super::check_prediction_window(args.validation_horizon, state_fit_secs)?;
    if !(args.max_rel_std > 0.0) {
        bail!("--max-rel-std must be > 0, got {}", args.max_rel_std);
    }
    if !(args.holdout > 0.0 && args.holdout < 1.0) {
        bail!("--holdout must be in (0, 1), got {}", args.holdout);
    }
    if !(args.level_tolerance >= 0.0) {
        bail!(
            "--level-tolerance must be ≥ 0, got {}",
            args.level_tolerance
        );
    }
    let rec = Recording::open_with(&args.input, ReadOptions::analysis())?;
    rec.require_joints()?;
    let mut losses = Vec::new();
    if let Some(why) = report::describe_loss(&rec) {
        eprintln!("warning: {why}");
        losses.push(why);
    }
    let nominal = rec.metadata.get(META_ROBOT).with_context(|| {
        format!(
            "{} has no `{META_ROBOT}` metadata record; the fit starts from it",
            rec.path.display()
        )
    })?;
    let start = match &args.params {
        Some(path) => crate::model_params::with_overrides_from(nominal, path)?,
        None => ModelParams::from_metadata(nominal, META_ROBOT)
            .with_context(|| format!("in {}", rec.path.display()))?,
    };
    let truth = match rec.metadata.get(META_SIM_TRUTH) {
        Some(values) => Some(
            ModelParams::from_metadata(values, META_SIM_TRUTH)
                .with_context(|| format!("in {}", rec.path.display()))?,
        ),
        None => None,
    };
    let data = ReplayData::from_recording(&rec)?;
    let other = match &args.validate {
        Some(path) => {
            let other = Recording::open_with(path, ReadOptions::analysis())?;
            other.require_joints()?;
            if let Some(why) = report::describe_loss(&other) {
                eprintln!("warning: {why}");
                losses.push(why);
            }
            Some(ReplayData::from_recording(&other)?)
        }
        None => None,
    };
    let mut options = LadderOptions {
        fit: FitOptions {
            horizon_secs: args.horizon,
            state_fit_secs,
            delay: !args.no_delay,
            ..FitOptions::default()
        },
        levels: match args.friction {
            FrictionChoice::Auto => FrictionModel::ALL.to_vec(),
            FrictionChoice::Level(level) => vec![level],
        },
        validation_horizon_secs: args.validation_horizon,
        tolerance: args.level_tolerance,
        single_start: args.single_start,
    };
    options.fit.solver.identifiable_rel_std = args.max_rel_std;
    options.fit.solver.max_iterations = args.max_iterations;
    if args.params.is_none() {
        // One torque scale is not observable from duty and angle; the masses fix it (docs/sysid.md).
        eprintln!(
            "note: the link masses are the file's nominal ones; their error goes into every fitted \
             value as a common scale error that the ± figures do not include (give the weighed \
             masses with --params, e.g. `[leg] m2_kg = 0.37`)"
        );
    }
    // Estimation and validation data: the whole file and the other one, or the file's first
    // part and its tail.
    let split_secs = data.duration_secs() * (1.0 - args.holdout);
    let (estimation, validation) = match other {
        Some(v) => (data.clone(), v),
        None => {
            let split = data.tick_at(split_secs);
            if split < 2 || data.len() - split < 2 {
                bail!(
                    "{} has {} ticks: too short to hold out {} of it for validation (give --validate)",
                    args.input.display(),
                    data.len(),
                    args.holdout
                );
            }
            (data.slice(0..split), data.slice(split..data.len()))
        }
    };
    let display = ProgressDisplay::on_a_terminal();
    let ladder = ladder::run(&estimation, &validation, &start, &options, &mut |p| {
        display.show(p)
    });
    // Without --validate the levels saw the first part only: the chosen one is fitted again to
    // all of the recording, and that is what is written. The ladder keeps its levels' fits to
    // the first part, which its table compares. (The refit once replaced the chosen level's,
    // and its RMS over the whole recording, beside the other start's over the first part,
    // made the kept start look the worse one.)
    let refit = args.validate.is_none().then(|| {
        let chosen = ladder.chosen().level;
        log::info!("fitting {chosen} to the whole recording");
        display.message(format!(
            "fitting {chosen} (chosen) to the whole recording, {:.1} s",
            data.duration_secs()
        ));
        fit_level(
            &data,
            &ladder.chosen().solution.params,
            chosen,
            &options.fit,
        )
    });
    display.done();
    let validation_source = describe_validation(args, &data, split_secs);
    let solution = refit.as_ref().unwrap_or(&ladder.chosen().solution);

    let header = vec![
        format!(
            "analyzer fit {} ({} ticks), {} s-ahead prediction error",
            args.input.display(),
            rec.ticks.len(),
            args.horizon
        ),
        format!(
            "friction level {} (chosen by validation on {validation_source})",
            ladder.chosen().level
        ),
        format!(
            "k-step RMSE over all joints: {:.3e} rad with the starting values, {:.3e} rad fitted",
            solution.rms_start_rad, solution.rms_fitted_rad
        ),
        format!(
            "started from the file's `{META_ROBOT}` record{}",
            args.params
                .as_ref()
                .map(|p| format!(" with {} over it", p.display()))
                .unwrap_or_default()
        ),
    ];
    std::fs::write(&args.out, params_file::render(solution, &header))
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    if args.json {
        let mut value = summary::to_json(solution, truth.as_ref());
        value["ladder"] = ladder_report::to_json(&ladder, refit.as_ref(), &validation_source);
        value["file"] = args.input.display().to_string().into();
        value["out"] = args.out.display().to_string().into();
        value["data_loss"] = if losses.is_empty() {
            serde_json::Value::Null
        } else {
            losses.join("; ").into()
        };
        serde_json::to_writer_pretty(&mut *out, &value)?;
        writeln!(out)?;
    } else {
        ladder_report::print(out, &ladder, refit.as_ref(), &validation_source)?;
        writeln!(out)?;
        summary::print_table(out, solution, truth.as_ref())?;
        writeln!(out, "wrote {}", args.out.display())?;
    }
    Ok(if losses.is_empty() {
        Outcome::Complete
    } else {
        Outcome::DataLoss
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_fit_of_smooth_friction_alone_takes_the_longer_restart_fit() {
        let smooth = FrictionChoice::Level(FrictionModel::CoulombViscous);
        assert_eq!(default_state_fit_secs(smooth), 0.1);
        for choice in [
            FrictionChoice::Auto,
            FrictionChoice::Level(FrictionModel::Stribeck),
            FrictionChoice::Level(FrictionModel::Stiction),
        ] {
            assert_eq!(default_state_fit_secs(choice), 0.05, "{choice:?}");
        }
    }
}
