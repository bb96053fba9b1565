//! The analysis in Rerun, laid out for a person: per joint one plot of the measured and the
//! k-step-ahead predicted angle and one of the k-step error on its own axis, the commanded duties,
//! the leg in 3D (O1–O4 line strips, measured and predicted, with the body outline and a ground
//! grid), the open-loop prediction in its own tab (until [`crate::analysis::OpenLoopExtent::Drawn`]
//! ends it, ten seconds after it has lost the measurement; the diagnosis log says where), the
//! residual diagnosis as a text log. Timelines `time` (since the first tick, the
//! default) and `wall_time` (when the file knows the realtime − monotonic offset).
//!
//! What goes into the .rrd is chosen so an hour at 1 kHz stays smaller than its recording (a
//! Rerun row costs 8 bytes per timeline per entity plus 8 per f64, and compresses little), and
//! so the analyzer holds a bounded number of rows however long the recording: the analysis
//! keeps them as it goes (`analysis::ViewerRows`):
//! - each plot is one entity, so its lines share one time column;
//! - plots take every tick up to `MAX_PLOT_ROWS` (600 000) rows, else every n-th tick, n the
//!   least power of two that fits (every 8th for an hour at 1 kHz); the open-loop trace, as far
//!   as it is drawn, within a quarter of that budget;
//! - the 3D leg every n-th tick, as the recorder writes the file's `/tf` (`viz_rate_hz`), up to
//!   `MAX_LEG_FRAMES` (400 000) frames: 2.2 h at 50 Hz, and every second frame, then every
//!   fourth, past that.
//!
//! (The budgets are in `analysis/viewer_rows.rs`.)
//!
//! Every tick at full rate stays available in `--export` and `--mcap-out`.
//!
//! Bulk series go through `send_columns`, in blocks. The blueprint (views, ranges, camera,
//! grid, default timeline) is built in code: [`blueprint`].

pub mod blueprint;

use anyhow::{Context, Result};
use dynamics::{LegCorner, Quadruped, Vector3};
use rerun::{RecordingStream, TimeColumn};

use crate::analysis::{Analysis, ThinnedRows, ViewerRows};
use minibot_log::JOINT_COUNT;

/// Rows per `send_columns` call.
const BLOCK_ROWS: usize = 250_000;
/// The 3D leg's rate when the file has no `/tf` to take it from, Hz (the recorder's default
/// `viz_rate_hz`).
pub const DEFAULT_LEG_RATE_HZ: f64 = 50.0;

/// The timeline of the time since the first tick (duration, the default one).
pub const TIMELINE_TIME: &str = "time";
/// The timeline of wall-clock time (timestamp), when the file gives the clock offset.
pub const TIMELINE_WALL: &str = "wall_time";

/// Entity paths, in one place for the blueprint and the tests.
pub fn joint_root(name: &str) -> String {
    format!("joints/{name}")
}
pub const DUTY_ROOT: &str = "duty";
pub const OPEN_LOOP_ROOT: &str = "open_loop";
/// The residual diagnosis, one text log entry per joint (`diagnosis.rs`).
pub const DIAGNOSIS_ROOT: &str = "diagnosis";
pub const LEG_ROOT: &str = "leg";

/// How the viewer logs, beyond the analysis itself.
#[derive(Debug, Clone, Copy)]
pub struct ViewerOptions {
    /// realtime − monotonic, ns: gives the `wall_time` timeline. `None`: no wall clock.
    pub wall_offset_nanos: Option<i64>,
}

/// One line of a plot: one value per row of the plot's [`ThinnedRows`].
pub struct Line {
    pub name: String,
    pub color: [u8; 3],
    pub values: Vec<f64>,
}

/// The rows the viewer draws of `a` (analysed with `AnalysisOptions::viewer`).
pub fn rows_of(a: &Analysis) -> Result<&ViewerRows> {
    a.viewer_rows.as_ref().context(
        "internal error: the analysis kept no rows for the viewer (AnalysisOptions::viewer off)",
    )
}

/// How a plot's y range is chosen: the data's range padded, but never narrower than `min_span`
/// (so a joint at rest is a flat line in a sensible window, not noise on a ±1e-13 axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangePolicy {
    pub min_span: f64,
}

/// One plot of one joint: one entity (`joints/<name>/<leaf>`, one time column for all its
/// lines), one time-series view.
pub struct JointPlot {
    pub leaf: &'static str,
    pub title: String,
    pub lines: Vec<Line>,
    pub range: RangePolicy,
}

/// Angle plots: at least 0.1 rad (5.7°) tall.
pub const ANGLE_RANGE: RangePolicy = RangePolicy { min_span: 0.1 };
/// Error plots: at least 0.01 rad (0.57°) tall.
pub const ERROR_RANGE: RangePolicy = RangePolicy { min_span: 0.01 };
/// The duty plot: at least 0.2 tall.
pub const DUTY_RANGE: RangePolicy = RangePolicy { min_span: 0.2 };

const MEASURED_RGB: [u8; 3] = [30, 120, 220];
const PREDICTED_RGB: [u8; 3] = [230, 120, 20];
const NOMINAL_RGB: [u8; 3] = [150, 150, 150];
const ERROR_RGB: [u8; 3] = [200, 30, 30];

/// The colour's name in a plot title (the joint plots name their lines there instead of in a
/// legend, which would hide the start of the run in a corner of the plot).
fn color_name(rgb: [u8; 3]) -> &'static str {
    match rgb {
        MEASURED_RGB => "blue",
        PREDICTED_RGB => "orange",
        NOMINAL_RGB => "grey",
        ERROR_RGB => "red",
        _ => "",
    }
}

/// `"<what>: measured (blue), predicted (orange)"`.
fn titled(what: &str, lines: &[Line]) -> String {
    let names: Vec<String> = lines
        .iter()
        .map(|l| format!("{} ({})", l.name, color_name(l.color)))
        .collect();
    format!("{what}: {}", names.join(", "))
}
const JOINT_RGB: [[u8; 3]; JOINT_COUNT] = [[30, 160, 80], [120, 60, 200], [200, 160, 0]];

fn difference(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}

/// The plots of joint `j`, in the order the views show them (left to right). `nominal`: the
/// nominal model's analysis when `a` uses other parameters (`--params`), drawn beside it.
///
/// Per-joint extra series (residuals, …) go here: a line on an existing plot, or a new
/// [`JointPlot`] with its own `leaf`; the blueprint gives every plot a view.
pub fn joint_plots(a: &Analysis, nominal: Option<&Analysis>, j: usize) -> Result<Vec<JointPlot>> {
    let rows = &rows_of(a)?.plots.rows;
    let measured: Vec<f64> = rows.iter().map(|r| r.measured_q_rad[j]).collect();
    let predicted: Vec<f64> = rows.iter().map(|r| r.predicted_q_rad[j]).collect();
    let (predicted_name, error_name) = match nominal {
        Some(_) => ("fitted model", "fitted model"),
        None => ("k-step prediction", "k-step error"),
    };
    let mut error = vec![Line {
        name: error_name.into(),
        color: ERROR_RGB,
        values: difference(&predicted, &measured),
    }];
    let nominal_predicted = match nominal {
        Some(n) => {
            let nominal_rows = &rows_of(n)?.plots;
            anyhow::ensure!(
                nominal_rows.keys() == rows_of(a)?.plots.keys(),
                "internal error: the nominal model's rows are not the fitted one's"
            );
            let q: Vec<f64> = nominal_rows
                .rows
                .iter()
                .map(|r| r.predicted_q_rad[j])
                .collect();
            error.push(Line {
                name: "nominal model".into(),
                color: NOMINAL_RGB,
                values: difference(&q, &measured),
            });
            Some(q)
        }
        None => None,
    };
    let mut angle = vec![
        Line {
            name: "measured".into(),
            color: MEASURED_RGB,
            values: measured,
        },
        Line {
            name: predicted_name.into(),
            color: PREDICTED_RGB,
            values: predicted,
        },
    ];
    if let Some(q) = nominal_predicted {
        angle.push(Line {
            name: "nominal model".into(),
            color: NOMINAL_RGB,
            values: q,
        });
    }
    let name = &a.joint_names[j];
    Ok(vec![
        JointPlot {
            leaf: "angle",
            title: titled(&format!("{name}, rad"), &angle),
            lines: angle,
            range: ANGLE_RANGE,
        },
        JointPlot {
            leaf: "error",
            title: match error.len() {
                1 => format!("{name} k-step error (predicted − measured), rad"),
                _ => titled(&format!("{name} k-step error, rad"), &error),
            },
            lines: error,
            range: ERROR_RANGE,
        },
    ])
}

/// The y range `policy` gives `lines`: [min, max] of the finite values, padded by 5 % of the
/// span on each side, widened about its middle to `min_span`.
pub fn y_range(lines: &[Line], policy: RangePolicy) -> [f64; 2] {
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.values.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo > hi {
        return [-policy.min_span / 2.0, policy.min_span / 2.0];
    }
    let pad = 0.05 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    if hi - lo >= policy.min_span {
        [lo, hi]
    } else {
        let mid = (lo + hi) / 2.0;
        [mid - policy.min_span / 2.0, mid + policy.min_span / 2.0]
    }
}

/// Where the viewer's rows sit in time: the first tick's log time, and the wall clock.
#[derive(Clone, Copy)]
struct Clock {
    t0_nanos: i64,
    wall: Option<i64>,
}

impl Clock {
    /// The timelines of rows logged at `log_time_nanos`: `time` (since the first tick) and,
    /// with the clock offset, `wall_time`.
    fn time_columns(self, log_time_nanos: &[i64]) -> Vec<TimeColumn> {
        let mut columns = vec![TimeColumn::new_duration_nanos(
            TIMELINE_TIME,
            log_time_nanos.iter().map(|&t| t - self.t0_nanos),
        )];
        if let Some(offset) = self.wall {
            columns.push(TimeColumn::new_timestamp_nanos_since_epoch(
                TIMELINE_WALL,
                log_time_nanos.iter().map(|&t| t + offset),
            ));
        }
        columns
    }
}

/// The rows `0..rows` in blocks of [`BLOCK_ROWS`], one `send_columns` call each.
fn blocks(rows: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    (0..rows)
        .step_by(BLOCK_ROWS)
        .map(move |from| from..(from + BLOCK_ROWS).min(rows))
}

/// Sends one scalar per line per row to `path` (names and colours static), in blocks.
fn send_lines(
    rec: &RecordingStream,
    path: &str,
    lines: &[Line],
    log_time_nanos: &[i64],
    clock: Clock,
) -> Result<()> {
    rec.log_static(
        path,
        &rerun::SeriesLines::new()
            .with_names(lines.iter().map(|l| l.name.as_str()))
            .with_colors(lines.iter().map(|l| l.color))
            .with_widths(lines.iter().map(|_| 1.5f32)),
    )?;
    let width = lines.len();
    for block in blocks(log_time_nanos.len()) {
        let values = block
            .clone()
            .flat_map(|k| lines.iter().map(move |l| l.values[k]));
        rec.send_columns(
            path,
            clock.time_columns(&log_time_nanos[block.clone()]),
            rerun::Scalars::new(values).columns(std::iter::repeat_n(width, block.len()))?,
        )?;
        // Let the sink catch up, so memory holds one block, not the whole hour.
        rec.flush_blocking()?;
    }
    Ok(())
}

/// The duties of every joint, one line each.
pub fn duty_lines(a: &Analysis) -> Result<Vec<Line>> {
    let rows = &rows_of(a)?.plots.rows;
    Ok((0..JOINT_COUNT)
        .map(|j| Line {
            name: a.joint_names[j].clone(),
            color: JOINT_RGB[j],
            values: rows.iter().map(|r| f64::from(r.duty[j])).collect(),
        })
        .collect())
}

/// The open-loop prediction of every joint (one prediction from the first measured state).
fn open_loop_lines(a: &Analysis, open_loop: &ThinnedRows<[f64; JOINT_COUNT]>) -> Vec<Line> {
    (0..JOINT_COUNT)
        .map(|j| Line {
            name: a.joint_names[j].clone(),
            color: JOINT_RGB[j],
            values: open_loop.rows.iter().map(|q| q[j]).collect(),
        })
        .collect()
}

/// Logs the whole analysis to `rec` (the blueprint separately: [`blueprint::send`]).
pub fn log_analysis(
    rec: &RecordingStream,
    a: &Analysis,
    nominal: Option<&Analysis>,
    options: &ViewerOptions,
) -> Result<()> {
    let rows = rows_of(a)?;
    let Some(&t0_nanos) = rows.plots.log_time_nanos.first() else {
        return Ok(());
    };
    let clock = Clock {
        t0_nanos,
        wall: options.wall_offset_nanos,
    };
    let times = &rows.plots.log_time_nanos;
    for j in 0..JOINT_COUNT {
        for plot in joint_plots(a, nominal, j)? {
            let path = format!("{}/{}", joint_root(&a.joint_names[j]), plot.leaf);
            send_lines(rec, &path, &plot.lines, times, clock)?;
        }
    }
    send_lines(rec, DUTY_ROOT, &duty_lines(a)?, times, clock)?;
    let open_loop = &rows.open_loop.rows;
    send_lines(
        rec,
        OPEN_LOOP_ROOT,
        &open_loop_lines(a, open_loop),
        &open_loop.log_time_nanos,
        clock,
    )?;
    log_diagnosis(rec, a)?;
    log_leg(rec, a, clock)
}

/// The residual diagnosis as a text log at the start of the recording: one entry per joint,
/// its diagnosis and the correlations it rests on (a warning when a signal is named).
fn log_diagnosis(rec: &RecordingStream, a: &Analysis) -> Result<()> {
    rec.set_duration_secs(TIMELINE_TIME, 0.0);
    for (name, d) in a.joint_names.iter().zip(&a.diagnosis) {
        let c = &d.correlations;
        let text = format!(
            "{name}: {} (ρ with held creep {:.2}, sign(q̇) slow {:.2}, q̇ {:.2}, q {:.2}, \
             duty Δ4ms {:.2}, q̈ {:.2})",
            d.diagnosis,
            c.held_creep,
            c.low_speed_sign,
            c.velocity,
            c.position,
            c.shifted_duty,
            c.acceleration
        );
        let level = if d.strongest.is_some() {
            rerun::TextLogLevel::WARN
        } else {
            rerun::TextLogLevel::INFO
        };
        rec.log(DIAGNOSIS_ROOT, &rerun::TextLog::new(text).with_level(level))?;
    }
    if let Some(text) = open_loop_note(a)? {
        // The level set, or the viewer shows the last entry's (a WARN) beside it.
        let note = rerun::TextLog::new(text).with_level(rerun::TextLogLevel::INFO);
        rec.log(DIAGNOSIS_ROOT, &note)?;
    }
    rec.reset_time();
    Ok(())
}

/// Where the drawn open loop ends, when that is before the recording does: the spans it stops
/// after, so an open-loop plot that stops is not taken for a recording that does.
fn open_loop_note(a: &Analysis) -> Result<Option<String>> {
    let drawn = &rows_of(a)?.open_loop;
    let Some(end_secs) = drawn.last_secs else {
        return Ok(None);
    };
    if drawn.ticks >= a.ticks {
        return Ok(None);
    }
    let last_secs = a.duration_secs;
    let passed_secs = a
        .open_loop_span
        .iter()
        .map(|s| s.within_secs)
        .fold(0.0, f64::max);
    Ok(Some(format!(
        "open loop drawn to {end_secs:.1} s of {last_secs:.1} s: every joint's error had passed \
         {threshold} rad by {passed_secs:.2} s, and after that the prediction only spins off",
        threshold = crate::metrics::OPEN_LOOP_THRESHOLD_RAD,
    )))
}

/// The body outline (a rectangle in the z = 0 plane of the body frame), m.
pub fn body_outline() -> [[f32; 3]; 5] {
    let robot = Quadruped::default();
    let (l, w) = (robot.body.length_m / 2.0, robot.body.width_m / 2.0);
    [
        [l, w, 0.0],
        [l, -w, 0.0],
        [-l, -w, 0.0],
        [-l, w, 0.0],
        [l, w, 0.0],
    ]
    .map(|p| p.map(|x| x as f32))
}

/// The leg as line strips O1–O4 at the body's front-left corner, measured and predicted, and the
/// body outline; at the rate its rows were kept at.
fn log_leg(rec: &RecordingStream, a: &Analysis, clock: Clock) -> Result<()> {
    let robot = Quadruped::default();
    rec.log_static(
        format!("{LEG_ROOT}/body"),
        &rerun::LineStrips3D::new([body_outline()]).with_colors([[160, 160, 160]]),
    )?;
    rec.log_static(LEG_ROOT, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    let leg = &rows_of(a)?.leg;
    let strip = |q: [f64; JOINT_COUNT]| -> Vec<[f32; 3]> {
        robot
            .link_ends_in_body(&a.model, LegCorner::FrontLeft, &Vector3::from(q))
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect()
    };
    type Angles = fn(&crate::analysis::LegRow) -> [f64; JOINT_COUNT];
    let series: [(&str, Angles, [u8; 3]); 2] = [
        ("measured", |r| r.measured_q_rad, MEASURED_RGB),
        ("predicted", |r| r.predicted_q_rad, PREDICTED_RGB),
    ];
    for (leaf, angles, rgb) in series {
        let path = format!("{LEG_ROOT}/{leaf}");
        rec.log_static(
            path.as_str(),
            &rerun::LineStrips3D::update_fields()
                .with_colors([rgb])
                .with_radii([0.004]),
        )?;
        for block in blocks(leg.len()) {
            let strips: Vec<Vec<[f32; 3]>> = leg.rows[block.clone()]
                .iter()
                .map(|r| strip(angles(r)))
                .collect();
            rec.send_columns(
                path.as_str(),
                clock.time_columns(&leg.log_time_nanos[block]),
                rerun::LineStrips3D::update_fields()
                    .with_strips(strips)
                    .columns_of_unit_batches()?,
            )?;
            rec.flush_blocking()?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
