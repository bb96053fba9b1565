//! The analysis in Rerun, laid out for a person: per joint one plot of the measured and the
//! k-step-ahead predicted angle and one of the k-step error on its own axis, the commanded duties,
//! the leg in 3D (O1–O4 line strips, measured and predicted, with the body outline and a ground
//! grid), the open-loop prediction in its own tab (until [`crate::analysis::OpenLoopExtent::Drawn`]
//! ends it, ten seconds after it has lost the measurement; the diagnosis log says where), the
//! residual diagnosis as a text log. Timelines `time` (since the first tick, the
//! default) and `wall_time` (when the file knows the realtime − monotonic offset).
//!
//! What goes into the .rrd is chosen so an hour at 1 kHz stays smaller than its recording (a
//! Rerun row costs 8 bytes per timeline per entity plus 8 per f64, and compresses little):
//! - each plot is one entity, so its lines share one time column;
//! - plots take every tick up to [`MAX_PLOT_ROWS`] rows, else every n-th tick
//!   (`n = ceil(ticks / MAX_PLOT_ROWS)`); the open-loop trace, as far as it is drawn, within a
//!   quarter of that budget;
//! - the 3D leg at the rate of the file's `/tf` (`viz_rate_hz`).
//!
//! Every tick at full rate stays available in `--export` and `--mcap-out`.
//!
//! Bulk series go through `send_columns`, in blocks so memory stays bounded on hour-long logs. The
//! blueprint (views, ranges, camera, grid, default timeline) is built in code: [`blueprint`].

pub mod blueprint;

use std::borrow::Cow;

use anyhow::Result;
use dynamics::{LegCorner, Quadruped, Vector3};
use rerun::{RecordingStream, TimeColumn};

use crate::analysis::Analysis;
use minibot_log::JOINT_COUNT;

/// Rows per `send_columns` call.
const BLOCK_ROWS: usize = 250_000;
/// The most rows a plot's entity gets: a line of 600 000 points is more than a screen shows
/// (an hour at 1 kHz thinned to 167 Hz still has ~170 points per second of zoom).
pub const MAX_PLOT_ROWS: usize = 600_000;
/// The open-loop trace drifts slowly: its row budget is this much smaller than the other plots'
/// (it only matters for a model whose open loop stays with an hour's measurement: one that loses
/// it is drawn for ~10 s past that, every tick).
const OPEN_LOOP_THINNING: usize = 4;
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
    /// The 3D leg's rate, Hz (the file's `/tf` rate).
    pub leg_rate_hz: f64,
}

/// One line of a plot: one value per tick, borrowed from the analysis where it holds them (an
/// hour at 1 kHz is 29 MB a line: copies of every line of a plot would be held at once).
pub struct Line<'a> {
    pub name: String,
    pub color: [u8; 3],
    pub values: Values<'a>,
}

/// A line's values: f64 (borrowed or computed), or the analysis's f32 duties read as f64.
pub enum Values<'a> {
    F64(Cow<'a, [f64]>),
    F32(&'a [f32]),
}

impl Values<'_> {
    pub fn get(&self, k: usize) -> f64 {
        match self {
            Values::F64(v) => v[k],
            Values::F32(v) => f64::from(v[k]),
        }
    }

    pub fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        let (a, b) = match self {
            Values::F64(v) => (Some(v.iter().copied()), None),
            Values::F32(v) => (None, Some(v.iter().map(|&d| f64::from(d)))),
        };
        a.into_iter().flatten().chain(b.into_iter().flatten())
    }
}

impl From<Vec<f64>> for Values<'static> {
    fn from(v: Vec<f64>) -> Self {
        Values::F64(Cow::Owned(v))
    }
}

/// How a plot's y range is chosen: the data's range padded, but never narrower than `min_span`
/// (so a joint at rest is a flat line in a sensible window, not noise on a ±1e-13 axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangePolicy {
    pub min_span: f64,
}

/// One plot of one joint: one entity (`joints/<name>/<leaf>`, one time column for all its
/// lines), one time-series view.
pub struct JointPlot<'a> {
    pub leaf: &'static str,
    pub title: String,
    pub lines: Vec<Line<'a>>,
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
fn titled(what: &str, lines: &[Line<'_>]) -> String {
    let names: Vec<String> = lines
        .iter()
        .map(|l| format!("{} ({})", l.name, color_name(l.color)))
        .collect();
    format!("{what}: {}", names.join(", "))
}
const JOINT_RGB: [[u8; 3]; JOINT_COUNT] = [[30, 160, 80], [120, 60, 200], [200, 160, 0]];

fn difference(a: &[f64], b: &[f64]) -> Values<'static> {
    Values::F64(Cow::Owned(a.iter().zip(b).map(|(x, y)| x - y).collect()))
}

/// The plots of joint `j`, in the order the views show them (left to right). `nominal`: the
/// nominal model's analysis when `a` uses other parameters (`--params`), drawn beside it.
///
/// Per-joint extra series (residuals, …) go here: a line on an existing plot, or a new
/// [`JointPlot`] with its own `leaf`; the blueprint gives every plot a view.
pub fn joint_plots<'a>(
    a: &'a Analysis,
    nominal: Option<&'a Analysis>,
    j: usize,
) -> Result<Vec<JointPlot<'a>>> {
    let measured = &a.measured_q_rad[j];
    let predicted = &a.horizon_columns()?[j];
    let (predicted_name, error_name) = match nominal {
        Some(_) => ("fitted model", "fitted model"),
        None => ("k-step prediction", "k-step error"),
    };
    let mut angle = vec![
        Line {
            name: "measured".into(),
            color: MEASURED_RGB,
            values: Values::F64(Cow::Borrowed(measured)),
        },
        Line {
            name: predicted_name.into(),
            color: PREDICTED_RGB,
            values: Values::F64(Cow::Borrowed(predicted)),
        },
    ];
    let mut error = vec![Line {
        name: error_name.into(),
        color: ERROR_RGB,
        values: difference(predicted, measured),
    }];
    if let Some(n) = nominal {
        let nominal_predicted = &n.horizon_columns()?[j];
        angle.push(Line {
            name: "nominal model".into(),
            color: NOMINAL_RGB,
            values: Values::F64(Cow::Borrowed(nominal_predicted)),
        });
        error.push(Line {
            name: "nominal model".into(),
            color: NOMINAL_RGB,
            values: difference(nominal_predicted, measured),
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
pub fn y_range(lines: &[Line<'_>], policy: RangePolicy) -> [f64; 2] {
    let (lo, hi) = lines
        .iter()
        .flat_map(|l| l.values.iter())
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

/// Every `stride`-th tick so a plot has at most `max_rows` rows.
pub fn stride_for(ticks: usize, max_rows: usize) -> usize {
    ticks.div_ceil(max_rows.max(1)).max(1)
}

/// The rows of the ticks at `rows`: `time` (since the first tick) and, with the clock offset,
/// `wall_time`.
fn time_columns(a: &Analysis, rows: &[usize], wall: Option<i64>) -> Vec<TimeColumn> {
    let t0 = a.log_time_nanos[0];
    let mut columns = vec![TimeColumn::new_duration_nanos(
        TIMELINE_TIME,
        rows.iter().map(|&k| a.log_time_nanos[k] - t0),
    )];
    if let Some(offset) = wall {
        columns.push(TimeColumn::new_timestamp_nanos_since_epoch(
            TIMELINE_WALL,
            rows.iter().map(|&k| a.log_time_nanos[k] + offset),
        ));
    }
    columns
}

/// Sends one scalar per line per row to `path` (names and colours static), in blocks.
fn send_lines(
    rec: &RecordingStream,
    a: &Analysis,
    path: &str,
    lines: &[Line<'_>],
    rows: &[usize],
    wall: Option<i64>,
) -> Result<()> {
    rec.log_static(
        path,
        &rerun::SeriesLines::new()
            .with_names(lines.iter().map(|l| l.name.as_str()))
            .with_colors(lines.iter().map(|l| l.color))
            .with_widths(lines.iter().map(|_| 1.5f32)),
    )?;
    let width = lines.len();
    for block in rows.chunks(BLOCK_ROWS) {
        let values = block
            .iter()
            .flat_map(|&k| lines.iter().map(move |l| l.values.get(k)));
        rec.send_columns(
            path,
            time_columns(a, block, wall),
            rerun::Scalars::new(values).columns(std::iter::repeat_n(width, block.len()))?,
        )?;
        // Let the sink catch up, so memory holds one block, not the whole hour.
        rec.flush_blocking()?;
    }
    Ok(())
}

/// The duties of every joint, one line each.
pub fn duty_lines(a: &Analysis) -> Vec<Line<'_>> {
    (0..JOINT_COUNT)
        .map(|j| Line {
            name: a.joint_names[j].clone(),
            color: JOINT_RGB[j],
            values: Values::F32(&a.duty[j]),
        })
        .collect()
}

/// The open-loop prediction of every joint (one prediction from the first measured state).
fn open_loop_lines(a: &Analysis) -> Result<Vec<Line<'_>>> {
    let open_loop = a.open_loop_drawn()?;
    Ok((0..JOINT_COUNT)
        .map(|j| Line {
            name: a.joint_names[j].clone(),
            color: JOINT_RGB[j],
            values: Values::F64(Cow::Borrowed(&open_loop[j])),
        })
        .collect())
}

/// Logs the whole analysis to `rec` (the blueprint separately: [`blueprint::send`]).
pub fn log_analysis(
    rec: &RecordingStream,
    a: &Analysis,
    nominal: Option<&Analysis>,
    options: &ViewerOptions,
) -> Result<()> {
    let n = a.log_time_nanos.len();
    if n == 0 {
        return Ok(());
    }
    let wall = options.wall_offset_nanos;
    let stride = stride_for(n, MAX_PLOT_ROWS);
    let rows: Vec<usize> = (0..n).step_by(stride).collect();
    for j in 0..JOINT_COUNT {
        for plot in joint_plots(a, nominal, j)? {
            let path = format!("{}/{}", joint_root(&a.joint_names[j]), plot.leaf);
            send_lines(rec, a, &path, &plot.lines, &rows, wall)?;
        }
    }
    send_lines(rec, a, DUTY_ROOT, &duty_lines(a), &rows, wall)?;
    let open_loop = open_loop_lines(a)?;
    let open_ticks = a.open_loop_drawn()?[0].len().min(n);
    let open_stride = stride_for(open_ticks, MAX_PLOT_ROWS / OPEN_LOOP_THINNING);
    let open_rows: Vec<usize> = (0..open_ticks).step_by(open_stride).collect();
    send_lines(rec, a, OPEN_LOOP_ROOT, &open_loop, &open_rows, wall)?;
    log_diagnosis(rec, a)?;
    log_leg(rec, a, options)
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
    let drawn = a.open_loop_drawn()?[0].len();
    let (Some(&end_secs), Some(&last_secs)) = (
        drawn.checked_sub(1).and_then(|k| a.time_secs.get(k)),
        a.time_secs.last(),
    ) else {
        return Ok(None);
    };
    if drawn >= a.time_secs.len() {
        return Ok(None);
    }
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
/// body outline; at `options.leg_rate_hz`.
fn log_leg(rec: &RecordingStream, a: &Analysis, options: &ViewerOptions) -> Result<()> {
    let robot = Quadruped::default();
    rec.log_static(
        format!("{LEG_ROOT}/body"),
        &rerun::LineStrips3D::new([body_outline()]).with_colors([[160, 160, 160]]),
    )?;
    rec.log_static(LEG_ROOT, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    let n = a.time_secs.len();
    let duration = a.time_secs.last().copied().unwrap_or(0.0).max(1e-9);
    let rate = options.leg_rate_hz.max(1e-3);
    let stride = ((n as f64 / duration / rate).round() as usize).max(1);
    let rows: Vec<usize> = (0..n).step_by(stride).collect();
    let strip = |q: &[Vec<f64>; JOINT_COUNT], k: usize| -> Vec<[f32; 3]> {
        let qk = Vector3::from_fn(|j, _| q[j][k]);
        robot
            .link_ends_in_body(&a.model, LegCorner::FrontLeft, &qk)
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect()
    };
    for (leaf, q, rgb) in [
        ("measured", &a.measured_q_rad, MEASURED_RGB),
        ("predicted", a.horizon_columns()?, PREDICTED_RGB),
    ] {
        let path = format!("{LEG_ROOT}/{leaf}");
        rec.log_static(
            path.as_str(),
            &rerun::LineStrips3D::update_fields()
                .with_colors([rgb])
                .with_radii([0.004]),
        )?;
        for block in rows.chunks(BLOCK_ROWS) {
            let strips: Vec<Vec<[f32; 3]>> = block.iter().map(|&k| strip(q, k)).collect();
            rec.send_columns(
                path.as_str(),
                time_columns(a, block, options.wall_offset_nanos),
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
