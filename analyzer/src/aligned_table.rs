//! The aligned table as a polars DataFrame, and its export; the summary table as another.
//!
//! One row per tick: time; per joint the measured, predicted (k-step-ahead) and open-loop angle
//! and the error; the commanded duty; O2–O4 measured and predicted, in the leg's base frame.

use std::path::Path;

use anyhow::{Context, Result, bail};
use dynamics::{LegModel, Vector3};
use polars::prelude::*;

use crate::analysis::Analysis;
use crate::metrics::Metrics;
use minibot_log::JOINT_COUNT;

/// The aligned table.
#[allow(clippy::needless_range_loop)] // k indexes three joints' columns at once
pub fn aligned(a: &Analysis) -> Result<DataFrame> {
    let n = a.time_secs.len();
    let open_loop = a.open_loop_whole()?;
    let predicted = a.horizon_columns()?;
    let mut cols = vec![Column::new("time_s".into(), a.time_secs.clone())];
    for j in 0..JOINT_COUNT {
        let name = &a.joint_names[j];
        let error: Vec<f64> = predicted[j]
            .iter()
            .zip(&a.measured_q_rad[j])
            .map(|(p, m)| p - m)
            .collect();
        cols.push(Column::new(
            format!("{name}_measured_rad").into(),
            a.measured_q_rad[j].clone(),
        ));
        cols.push(Column::new(
            format!("{name}_predicted_rad").into(),
            predicted[j].clone(),
        ));
        cols.push(Column::new(format!("{name}_error_rad").into(), error));
        cols.push(Column::new(
            format!("{name}_open_loop_rad").into(),
            open_loop[j].clone(),
        ));
        cols.push(Column::new(
            format!("{name}_duty").into(),
            a.duty[j]
                .iter()
                .map(|&d| f64::from(d))
                .collect::<Vec<f64>>(),
        ));
    }
    for (which, q) in [("measured", &a.measured_q_rad), ("predicted", predicted)] {
        let mut xyz: [[Vec<f64>; 3]; 3] = Default::default();
        for k in 0..n {
            let ends = a.model.link_ends(&Vector3::from_fn(|j, _| q[j][k]));
            for (i, p) in ends[1..].iter().enumerate() {
                for c in 0..3 {
                    xyz[i][c].push(p[c]);
                }
            }
        }
        for (i, point) in ["o2", "o3", "o4"].iter().enumerate() {
            for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                cols.push(Column::new(
                    format!("{point}_{axis}_{which}_m").into(),
                    std::mem::take(&mut xyz[i][c]),
                ));
            }
        }
    }
    Ok(DataFrame::new(n, cols)?)
}

/// One row per joint and per link end: RMSE and max error k-step-ahead; per joint how long the
/// open-loop prediction stays within the threshold and its RMSE over that span (NaN for the link
/// ends, which the span is not defined for).
pub fn summary(a: &Analysis) -> Result<DataFrame> {
    let names: Vec<String> = a
        .joint_names
        .iter()
        .map(|n| format!("{n} (rad)"))
        .chain(["O2 (m)", "O3 (m)", "O4 (m)"].map(String::from))
        .collect();
    let pick = |m: &Metrics, rmse: bool| -> Vec<f64> {
        m.joint_rad
            .iter()
            .chain(&m.link_end_m)
            .map(|s| if rmse { s.rmse } else { s.max })
            .collect()
    };
    let span = |f: fn(&crate::metrics::OpenLoopSpan) -> f64| -> Vec<f64> {
        a.open_loop_span
            .iter()
            .map(f)
            .chain([f64::NAN; 3])
            .collect()
    };
    let h = format!("{}s", a.options.horizon_secs);
    let cols = vec![
        Column::new("what".into(), names),
        Column::new(format!("rmse_{h}_ahead").into(), pick(&a.horizon, true)),
        Column::new(format!("max_{h}_ahead").into(), pick(&a.horizon, false)),
        Column::new("open_loop_within_s".into(), span(|s| s.within_secs)),
        Column::new("open_loop_rmse_within".into(), span(|s| s.rmse_rad)),
    ];
    Ok(DataFrame::new(JOINT_COUNT + 3, cols)?)
}

/// Writes `df` to `path`: Parquet or CSV by the extension.
pub fn export(df: &mut DataFrame, path: &Path) -> Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let file =
        || std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()));
    match ext.as_str() {
        "parquet" => {
            ParquetWriter::new(file()?)
                .finish(df)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        "csv" => {
            CsvWriter::new(file()?)
                .finish(df)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        _ => bail!(
            "--export {}: the extension must be .parquet or .csv",
            path.display()
        ),
    }
    Ok(())
}
