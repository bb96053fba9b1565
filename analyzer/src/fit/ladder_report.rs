//! The friction ladder for people (a table: each level's fit and validation) and for machines.

use std::io::Write;

use anyhow::Result;
use serde_json::json;

use super::ladder::{Ladder, LevelStart};
use super::solver::Solution;

/// The table of levels, the chosen one marked; `refit` is the chosen level fitted again to the
/// whole recording (when the levels saw its first part only).
pub fn print(
    out: &mut impl Write,
    ladder: &Ladder,
    refit: Option<&Solution>,
    validation_source: &str,
) -> Result<()> {
    let h = ladder.chosen().validation.scores.horizon_s;
    writeln!(out, "friction levels, validated on {validation_source}:")?;
    writeln!(
        out,
        "{:<18} {:>12} {:>34} {:>11} {:>24}",
        "",
        "fitted",
        format!("validation {h} s-ahead RMSE (rad)"),
        "",
        "NRMSE fit (%)"
    )?;
    writeln!(
        out,
        "{:<18} {:>12} {:>11} {:>11} {:>11} {:>11} {:>8} {:>7} {:>7}",
        "level", "RMS (rad)", "joint 0", "joint 1", "joint 2", "all", "joint 0", "1", "2"
    )?;
    for (i, l) in ladder.levels.iter().enumerate() {
        let s = &l.validation.scores;
        write!(
            out,
            "{:<18} {:>12.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.3e} {:>8.2} {:>7.2} {:>7.2}",
            l.level.name(),
            l.solution.rms_fitted_rad,
            s.rmse_rad[0],
            s.rmse_rad[1],
            s.rmse_rad[2],
            s.overall_rmse_rad,
            s.nrmse_fit_pct[0],
            s.nrmse_fit_pct[1],
            s.nrmse_fit_pct[2]
        )?;
        if i == ladder.chosen {
            write!(out, "  ← chosen")?;
        }
        writeln!(out)?;
    }
    for l in &ladder.levels {
        if let Some(other) = l.other_start_rms_rad {
            let (kept, not) = match l.start {
                LevelStart::Given => ("the starting parameters", "the first level's solution"),
                LevelStart::FirstLevel => ("the first level's solution", "the starting parameters"),
            };
            writeln!(
                out,
                "{}: kept the fit from {kept} ({:.3e} rad), not from {not} ({other:.3e} rad)",
                l.level.name(),
                l.solution.rms_fitted_rad
            )?;
        }
    }
    writeln!(
        out,
        "chosen: {}, the simplest level within {:.0} % of the best validation RMSE ({:.3e} rad)",
        ladder.chosen().level,
        100.0 * ladder.tolerance,
        ladder.best_rmse_rad()
    )?;
    if let Some(refit) = refit {
        writeln!(
            out,
            "{} fitted again to the whole recording: fitted RMS {:.3e} rad in {} iterations \
             (the parameters below)",
            ladder.chosen().level,
            refit.rms_fitted_rad,
            refit.iterations
        )?;
    }
    Ok(())
}

/// As [`print`], for machines: each level's fit to the estimation data, and `refit` as
/// `refit_whole_recording` (null when there was none).
pub fn to_json(
    ladder: &Ladder,
    refit: Option<&Solution>,
    validation_source: &str,
) -> serde_json::Value {
    let levels: Vec<serde_json::Value> = ladder
        .levels
        .iter()
        .map(|l| {
            json!({
                "level": l.level.name(),
                "fitted_rms_rad": l.solution.rms_fitted_rad,
                "start": l.start.name(),
                "other_start_fitted_rms_rad": l.other_start_rms_rad,
                "iterations": l.solution.iterations,
                "validation": l.validation.scores,
            })
        })
        .collect();
    json!({
        "validation_source": validation_source,
        "tolerance": ladder.tolerance,
        "chosen": ladder.chosen().level.name(),
        "levels": levels,
        "refit_whole_recording": refit.map(|r| json!({
            "fitted_rms_rad": r.rms_fitted_rad,
            "iterations": r.iterations,
        })),
    })
}
