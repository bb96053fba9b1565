//! The summary for people (a table) and for machines (`--json`).

use std::io::Write;

use anyhow::Result;
use serde_json::json;

use crate::aligned_table;
use crate::analysis::Analysis;
use crate::metrics::Metrics;
use minibot_log::Recording;

/// What was lost reading the file, in one sentence naming the file, or `None`.
pub fn describe_loss(rec: &Recording) -> Option<String> {
    if rec.loss.is_empty() {
        return None;
    }
    let mut parts = Vec::new();
    if let Some(at) = rec.loss.cut_off_at_byte() {
        parts.push(if at >= rec.file_bytes {
            format!(
                "the file ends at byte {at} without a footer (a crash, kill -9 or power cut?); \
                 what the recorder had not yet flushed is lost"
            )
        } else {
            format!(
                "the file is cut off at byte {at} of {} (a crash or power cut?)",
                rec.file_bytes
            )
        });
    }
    let damaged: Vec<String> = rec
        .loss
        .damaged_records()
        .map(ToString::to_string)
        .collect();
    if !damaged.is_empty() {
        parts.push(format!(
            "{} damaged chunk(s) skipped: {}",
            damaged.len(),
            damaged.join("; ")
        ));
    }
    if rec.loss.bad_message_count > 0 {
        parts.push(format!(
            "{} bad tick message(s) dropped: {}",
            rec.loss.bad_message_count,
            rec.loss
                .bad_messages()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    Some(format!(
        "{}: {}; recovered {} ticks ({:.3} s) up to the damage",
        rec.path.display(),
        parts.join("; "),
        rec.tick_count,
        rec.tick_log_time_range_nanos
            .map_or(0.0, |(a, b)| (b - a) as f64 * 1e-9)
    ))
}

/// The summary table (built as a DataFrame by `aligned_table::summary`) for people.
pub fn print_table(
    out: &mut impl Write,
    rec: &Recording,
    a: &Analysis,
    params_source: &str,
) -> Result<()> {
    let (n, duration) = (a.ticks, a.duration_secs);
    writeln!(
        out,
        "{}: {n} ticks over {duration:.3} s ({:.0} Hz){}",
        rec.path.display(),
        if duration > 0.0 {
            (n - 1) as f64 / duration
        } else {
            0.0
        },
        if rec.closed_cleanly() {
            ""
        } else {
            ", not closed cleanly"
        }
    )?;
    writeln!(out, "model: spatial leg, parameters from {params_source}")?;
    writeln!(out)?;
    let df = aligned_table::summary(a)?;
    let h = a.options.horizon_secs;
    let threshold = crate::metrics::OPEN_LOOP_THRESHOLD_RAD;
    writeln!(
        out,
        "{:<12} {:>25} {:>32}",
        "",
        format!("{h} s ahead ({} starts)", a.horizon_window_starts.len()),
        format!("open loop, until |e| > {threshold} rad")
    )?;
    writeln!(
        out,
        "{:<12} {:>12} {:>12} {:>19} {:>12}",
        "", "RMSE", "max", "within (s)", "RMSE"
    )?;
    let what = df.column("what")?.str()?.clone();
    let numbers: Vec<_> = df.columns()[1..]
        .iter()
        .map(|c| c.f64().cloned())
        .collect::<Result<_, _>>()?;
    for row in 0..df.height() {
        let (name, unit) = split_unit(what.get(row).unwrap_or(""));
        write!(out, "{name:<12}")?;
        for col in &numbers[..2] {
            write!(out, " {:>12}", si(col.get(row).unwrap_or(f64::NAN), unit))?;
        }
        if let Some(span) = a.open_loop_span.get(row) {
            let within = if span.exceeded {
                format!("{:.3}", span.within_secs)
            } else {
                format!("all {:.1}", span.within_secs)
            };
            write!(out, " {within:>19} {:>12}", si(span.rmse_rad, unit))?;
        }
        writeln!(out)?;
    }
    Ok(())
}

/// `"hip_roll (rad)"` → (`"hip_roll"`, `"rad"`); a label without a unit keeps it whole.
fn split_unit(label: &str) -> (&str, &str) {
    match label.strip_suffix(')').and_then(|l| l.rsplit_once(" (")) {
        Some((name, unit)) => (name, unit),
        None => (label, ""),
    }
}

/// `value` in `unit` with an SI prefix (n, µ, m; none from 1 up) and four significant digits:
/// 0.1529 rad → `152.9 mrad`, 3.2e-5 m → `32.00 µm`, 20.37 rad → `20.37 rad`.
pub fn si(value: f64, unit: &str) -> String {
    if !value.is_finite() {
        return format!("{value} {unit}");
    }
    if value == 0.0 {
        return format!("0 {unit}");
    }
    let exp3 = ((value.abs().log10() / 3.0).floor() as i32 * 3).clamp(-9, 0);
    let prefix = match exp3 {
        -9 => "n",
        -6 => "µ",
        -3 => "m",
        _ => "",
    };
    let scaled = value / 10f64.powi(exp3);
    // Round first, so 999.96 m becomes 1000 m rather than a fifth digit after the point.
    let magnitude = scaled.abs().log10().floor() as i32;
    let decimals = (3 - magnitude).clamp(0, 3) as usize;
    format!("{scaled:.decimals$} {prefix}{unit}")
}

/// All joints together: the RMSE over every joint's samples (√ of the mean square), rad.
fn all_joints_rmse(m: &Metrics) -> f64 {
    let (sum_sq, n) = m.joint_rad.iter().fold((0.0, 0usize), |(s, n), j| {
        (s + j.rmse * j.rmse * j.samples as f64, n + j.samples)
    });
    if n == 0 {
        f64::NAN
    } else {
        (sum_sq / n as f64).sqrt()
    }
}

/// The nominal model's k-step RMSE beside that of the parameters given (`--params`/
/// `--true-params`), per joint and over all joints, with their ratio (how much the fit, or the
/// truth, gained); and how long each one's open loop stays within the threshold.
pub fn print_side_by_side(out: &mut impl Write, nominal: &Analysis, a: &Analysis) -> Result<()> {
    writeln!(out)?;
    writeln!(
        out,
        "{:<12} {:>34} {:>26}",
        "RMSE",
        format!("{} s ahead", a.options.horizon_secs),
        format!(
            "open loop within {} rad (s)",
            crate::metrics::OPEN_LOOP_THRESHOLD_RAD
        )
    )?;
    writeln!(
        out,
        "{:<12} {:>12} {:>12} {:>8} {:>12} {:>12}",
        "", "nominal", "these", "gain", "nominal", "these"
    )?;
    let within = |x: &Analysis, j: usize| x.open_loop_span[j].within_secs;
    let rows = a
        .joint_names
        .iter()
        .enumerate()
        .map(|(j, name)| {
            let pick = |m: &Metrics| m.joint_rad[j].rmse;
            (
                name.as_str(),
                (pick(&nominal.horizon), pick(&a.horizon)),
                Some((within(nominal, j), within(a, j))),
            )
        })
        .chain(std::iter::once((
            "all joints",
            (
                all_joints_rmse(&nominal.horizon),
                all_joints_rmse(&a.horizon),
            ),
            None,
        )));
    for (name, (n, t), span) in rows {
        write!(
            out,
            "{name:<12} {:>12} {:>12} {:>8}",
            si(n, "rad"),
            si(t, "rad"),
            format!("{:.1}×", n / t)
        )?;
        if let Some((n, t)) = span {
            write!(out, " {n:>12.3} {t:>12.3}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}

fn metrics_json(a: &Analysis, m: &Metrics) -> serde_json::Value {
    let joints: serde_json::Map<String, serde_json::Value> = a
        .joint_names
        .iter()
        .zip(&m.joint_rad)
        .map(|(n, s)| {
            (
                n.clone(),
                json!({"rmse_rad": s.rmse, "max_rad": s.max, "samples": s.samples}),
            )
        })
        .collect();
    let ends: serde_json::Map<String, serde_json::Value> = ["O2", "O3", "O4"]
        .iter()
        .zip(&m.link_end_m)
        .map(|(n, s)| {
            (
                n.to_string(),
                json!({"rmse_m": s.rmse, "max_m": s.max, "samples": s.samples}),
            )
        })
        .collect();
    json!({"joints": joints, "link_ends": ends})
}

/// Per joint: how long the open loop stays within the threshold, and its RMSE and largest error
/// there. (No figure over the whole recording: a prediction that has spun off, 1400 turns in an
/// hour, gives an RMSE nobody can use, and computing it would ask for the whole open loop.)
fn open_loop_span_json(a: &Analysis) -> serde_json::Value {
    let joints: serde_json::Map<String, serde_json::Value> = a
        .joint_names
        .iter()
        .zip(&a.open_loop_span)
        .map(|(n, s)| {
            (
                n.clone(),
                json!({
                    "within_s": s.within_secs,
                    "exceeded": s.exceeded,
                    "rmse_rad": s.rmse_rad,
                    "max_rad": s.max_rad,
                    "samples": s.samples,
                }),
            )
        })
        .collect();
    json!({
        "threshold_rad": crate::metrics::OPEN_LOOP_THRESHOLD_RAD,
        "joints": joints,
    })
}

/// Per joint: the k-step residual's correlations, its diagnosis and its autocorrelation.
fn diagnosis_json(a: &Analysis) -> serde_json::Value {
    let joints: serde_json::Map<String, serde_json::Value> = a
        .joint_names
        .iter()
        .zip(&a.diagnosis)
        .map(|(n, d)| (n.clone(), json!(d)))
        .collect();
    json!({
        "threshold": crate::diagnosis::DIAGNOSIS_CORRELATION,
        "joints": joints,
    })
}

/// One line per joint: what the k-step residual follows, and its correlations.
pub fn print_diagnosis(out: &mut impl Write, a: &Analysis) -> Result<()> {
    writeln!(out)?;
    writeln!(
        out,
        "k-step residual vs: held creep, sign(q̇) slow, q̇, q, duty Δ4ms, q̈ (ρ); lags outside the \
         white band"
    )?;
    for (name, d) in a.joint_names.iter().zip(&a.diagnosis) {
        let c = &d.correlations;
        writeln!(
            out,
            "{name:<12} {:>5.2} {:>5.2} {:>5.2} {:>5.2} {:>5.2} {:>5.2}  {:>3.0} %  {}",
            c.held_creep,
            c.low_speed_sign,
            c.velocity,
            c.position,
            c.shifted_duty,
            c.acceleration,
            100.0 * d.lags_outside_band,
            d.diagnosis
        )?;
    }
    Ok(())
}

pub fn print_json(
    out: &mut impl Write,
    rec: &Recording,
    a: &Analysis,
    params_source: &str,
    loss: Option<&str>,
    nominal: Option<&Analysis>,
) -> Result<()> {
    let mut value = json!({
        "file": rec.path.display().to_string(),
        "ticks": a.ticks,
        "duration_s": a.duration_secs,
        "closed_cleanly": rec.closed_cleanly(),
        "data_loss": loss,
        "parameters": params_source,
        "horizon_s": a.options.horizon_secs,
        "horizon_windows": a.horizon_window_starts.len(),
        "k_step": metrics_json(a, &a.horizon),
        "open_loop_span": open_loop_span_json(a),
        "diagnosis": diagnosis_json(a),
    });
    if let Some(n) = nominal {
        // The same report for the file's nominal model, for the side-by-side comparison.
        value["nominal"] = json!({
            "k_step": metrics_json(n, &n.horizon),
            "open_loop_span": open_loop_span_json(n),
        });
    }
    serde_json::to_writer_pretty(&mut *out, &value)?;
    writeln!(out)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_at_a_glance_with_si_prefixes_and_four_digits() {
        assert_eq!(si(0.1529, "rad"), "152.9 mrad");
        assert_eq!(si(-0.01529, "rad"), "-15.29 mrad");
        assert_eq!(si(3.2e-5, "m"), "32.00 µm");
        assert_eq!(si(1.234e-10, "m"), "0.123 nm");
        assert_eq!(si(20.37, "rad"), "20.37 rad");
        assert_eq!(si(1529.4, "rad"), "1529 rad");
        assert_eq!(si(0.0, "rad"), "0 rad");
        assert_eq!(si(f64::NAN, "rad"), "NaN rad");
    }

    #[test]
    fn row_labels_lose_their_unit_to_the_cells() {
        assert_eq!(split_unit("hip_roll (rad)"), ("hip_roll", "rad"));
        assert_eq!(split_unit("O2 (m)"), ("O2", "m"));
        assert_eq!(split_unit("plain"), ("plain", ""));
    }
}
