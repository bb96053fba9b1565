//! The analysis in Rerun: per joint measured, predicted and error under one root so they share a
//! plot; commanded duty; the leg in 3D (O1–O4 as line strips, measured and predicted, body frame,
//! metres); timelines from log time; a blueprint that lays it out.
//!
//! Bulk series go through `send_columns`, in blocks so memory stays bounded on hour-long logs.

use anyhow::Result;
use dynamics::{LegCorner, Quadruped, Vector3};
use rerun::blueprint::{Blueprint, Horizontal, Spatial3DView, TimeSeriesView, Vertical};
use rerun::{RecordingStream, TimeColumn};

use crate::analysis::Analysis;
use crate::recording::JOINTS;

/// Rows per `send_columns` call.
const BLOCK_ROWS: usize = 250_000;
/// The 3D leg is drawn at most this often: a viewer cannot show more, and it keeps files small.
const LEG_RATE_HZ: f64 = 100.0;

/// Entity paths, in one place for the blueprint and the tests.
pub fn joint_root(name: &str) -> String {
    format!("joints/{name}")
}
pub const DUTY_ROOT: &str = "duty";
pub const LEG_ROOT: &str = "leg";

/// 3D view of the leg beside one time-series view per joint and one of the duties.
pub fn blueprint(a: &Analysis) -> Blueprint {
    let mut plots: Vec<rerun::blueprint::ContainerLike> = a
        .joint_names
        .iter()
        .map(|n| {
            TimeSeriesView::new(format!("{n} (rad)"))
                .with_origin(joint_root(n))
                .into()
        })
        .collect();
    plots.push(
        TimeSeriesView::new("commanded duty")
            .with_origin(DUTY_ROOT)
            .into(),
    );
    Blueprint::new(Horizontal::new([
        Spatial3DView::new("leg (body frame, m)")
            .with_origin(LEG_ROOT)
            .into(),
        Vertical::new(plots).into(),
    ]))
}

fn time_columns(
    a: &Analysis,
    rows: std::ops::Range<usize>,
    wall_offset_nanos: Option<i64>,
) -> Vec<TimeColumn> {
    let t0 = a.log_time_nanos[0];
    let mut cols = vec![TimeColumn::new_duration_nanos(
        "time",
        a.log_time_nanos[rows.clone()].iter().map(|&t| t - t0),
    )];
    if let Some(offset) = wall_offset_nanos {
        cols.push(TimeColumn::new_timestamp_nanos_since_epoch(
            "log_time",
            a.log_time_nanos[rows].iter().map(|&t| t + offset),
        ));
    }
    cols
}

fn send_series(
    rec: &RecordingStream,
    a: &Analysis,
    path: &str,
    values: &[f64],
    wall: Option<i64>,
) -> Result<()> {
    let n = values.len();
    let mut start = 0;
    while start < n {
        let end = (start + BLOCK_ROWS).min(n);
        rec.send_columns(
            path,
            time_columns(a, start..end, wall),
            rerun::Scalars::new(values[start..end].iter().copied()).columns_of_unit_batches()?,
        )?;
        start = end;
    }
    Ok(())
}

/// Logs the whole analysis to `rec`. `wall_offset_nanos` (realtime − monotonic) adds a wall-clock
/// `log_time` timeline beside the `time` since the first tick.
pub fn log_analysis(
    rec: &RecordingStream,
    a: &Analysis,
    wall_offset_nanos: Option<i64>,
) -> Result<()> {
    let style = |rec: &RecordingStream, path: &str, name: &str, rgb: [u8; 3]| {
        rec.log_static(
            path,
            &rerun::SeriesLines::new()
                .with_names([name])
                .with_colors([rgb]),
        )
    };
    for j in 0..JOINTS {
        let root = joint_root(&a.joint_names[j]);
        let series: [(&str, [u8; 3], Vec<f64>); 4] = [
            ("measured", [30, 120, 220], a.measured_q_rad[j].clone()),
            ("predicted", [230, 120, 20], a.horizon_q_rad[j].clone()),
            ("open_loop", [150, 150, 150], a.open_loop_q_rad[j].clone()),
            (
                "error",
                [200, 30, 30],
                a.horizon_q_rad[j]
                    .iter()
                    .zip(&a.measured_q_rad[j])
                    .map(|(p, m)| p - m)
                    .collect(),
            ),
        ];
        for (leaf, rgb, values) in series {
            let path = format!("{root}/{leaf}");
            style(rec, &path, leaf, rgb)?;
            send_series(rec, a, &path, &values, wall_offset_nanos)?;
        }
        let duty_path = format!("{DUTY_ROOT}/{}", a.joint_names[j]);
        style(
            rec,
            &duty_path,
            &a.joint_names[j],
            [[30, 160, 80], [120, 60, 200], [200, 160, 0]][j],
        )?;
        send_series(rec, a, &duty_path, &a.duty[j], wall_offset_nanos)?;
    }
    log_leg(rec, a, wall_offset_nanos)
}

/// The leg as line strips O1–O4 at the body's front-left corner, measured and predicted, and the
/// body outline; decimated to [`LEG_RATE_HZ`].
fn log_leg(rec: &RecordingStream, a: &Analysis, wall: Option<i64>) -> Result<()> {
    let robot = Quadruped::default();
    let (l, w) = (robot.body.length_m / 2.0, robot.body.width_m / 2.0);
    let outline = [
        [l, w, 0.0],
        [l, -w, 0.0],
        [-l, -w, 0.0],
        [-l, w, 0.0],
        [l, w, 0.0],
    ]
    .map(|p| p.map(|x| x as f32));
    rec.log_static(
        format!("{LEG_ROOT}/body"),
        &rerun::LineStrips3D::new([outline]).with_colors([[160, 160, 160]]),
    )?;
    rec.log_static(LEG_ROOT, &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;

    let n = a.time_secs.len();
    let duration = a.time_secs.last().copied().unwrap_or(0.0).max(1e-9);
    let stride = ((n as f64 / duration / LEG_RATE_HZ).floor() as usize).max(1);
    let rows: Vec<usize> = (0..n).step_by(stride).collect();
    let strip = |q: &[Vec<f64>; JOINTS], k: usize| -> Vec<[f32; 3]> {
        let qk = Vector3::from_fn(|j, _| q[j][k]);
        robot
            .link_ends_in_body(&a.model, LegCorner::FrontLeft, &qk)
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect()
    };
    for (leaf, q, rgb) in [
        ("measured", &a.measured_q_rad, [30u8, 120, 220]),
        ("predicted", &a.horizon_q_rad, [230, 120, 20]),
    ] {
        let path = format!("{LEG_ROOT}/{leaf}");
        rec.log_static(
            path.as_str(),
            &rerun::LineStrips3D::update_fields()
                .with_colors([rgb])
                .with_radii([0.004]),
        )?;
        for block in rows.chunks(BLOCK_ROWS) {
            let t0 = a.log_time_nanos[0];
            let mut times = vec![TimeColumn::new_duration_nanos(
                "time",
                block.iter().map(|&k| a.log_time_nanos[k] - t0),
            )];
            if let Some(offset) = wall {
                times.push(TimeColumn::new_timestamp_nanos_since_epoch(
                    "log_time",
                    block.iter().map(|&k| a.log_time_nanos[k] + offset),
                ));
            }
            let strips: Vec<Vec<[f32; 3]>> = block.iter().map(|&k| strip(q, k)).collect();
            rec.send_columns(
                path.as_str(),
                times,
                rerun::LineStrips3D::update_fields()
                    .with_strips(strips)
                    .columns_of_unit_batches()?,
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use dynamics::{LegParams, SpatialLeg};
    use rerun::log::{Chunk, LogMsg};

    use super::*;
    use crate::analysis::AnalysisOptions;
    use crate::metrics;

    fn tiny_analysis(n: usize) -> Analysis {
        let model = SpatialLeg::new(LegParams::si());
        let wave =
            |phase: f64| -> Vec<f64> { (0..n).map(|k| (k as f64 * 0.01 + phase).sin()).collect() };
        let measured: [Vec<f64>; JOINTS] = [wave(0.0), wave(1.0), wave(2.0)];
        let predicted: [Vec<f64>; JOINTS] = [wave(0.1), wave(1.1), wave(2.1)];
        let view = |q: &[Vec<f64>; JOINTS]| -> [Vec<f64>; JOINTS] { q.clone() };
        let (m, p) = (view(&measured), view(&predicted));
        let m_ref: [&[f64]; JOINTS] = [&m[0], &m[1], &m[2]];
        let p_ref: [&[f64]; JOINTS] = [&p[0], &p[1], &p[2]];
        let stats = metrics::compute(&model, m_ref, p_ref);
        Analysis {
            joint_names: ["hip_roll".into(), "hip_pitch".into(), "knee".into()],
            log_time_nanos: (0..n as i64)
                .map(|k| 5_000_000_000 + k * 2_000_000)
                .collect(),
            time_secs: (0..n).map(|k| k as f64 * 0.002).collect(),
            duty: [wave(0.5), wave(0.6), wave(0.7)],
            measured_q_rad: measured,
            open_loop_q_rad: predicted.clone(),
            horizon_q_rad: predicted,
            horizon_window_starts: vec![0],
            open_loop: stats.clone(),
            horizon: stats,
            options: AnalysisOptions {
                horizon_secs: 0.5,
                state_fit_secs: 0.05,
            },
            model,
        }
    }

    #[test]
    fn logs_every_series_in_columns_and_the_leg_decimated() {
        let a = tiny_analysis(1000);
        let (rec, storage) = rerun::RecordingStreamBuilder::new("test")
            .with_blueprint(blueprint(&a))
            .memory()
            .unwrap();
        log_analysis(&rec, &a, Some(1_700_000_000_000_000_000)).unwrap();
        rec.flush_blocking().unwrap();
        let mut rows: BTreeMap<String, usize> = BTreeMap::new();
        for msg in storage.take() {
            if let LogMsg::ArrowMsg(_, arrow) = msg {
                let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
                *rows.entry(chunk.entity_path().to_string()).or_default() += chunk.num_rows();
            }
        }
        for j in ["hip_roll", "hip_pitch", "knee"] {
            for leaf in ["measured", "predicted", "open_loop", "error"] {
                // One row per tick, plus the static styling row.
                assert_eq!(
                    rows.get(&format!("/joints/{j}/{leaf}")),
                    Some(&1001),
                    "{rows:?}"
                );
            }
            assert_eq!(rows.get(&format!("/duty/{j}")), Some(&1001));
        }
        // 1000 ticks at 500 Hz over 2 s: the leg at ≤ 100 Hz is every 5th tick (200 rows) + style.
        assert_eq!(rows.get("/leg/measured"), Some(&201), "{rows:?}");
        assert_eq!(rows.get("/leg/predicted"), Some(&201));
        assert!(rows.contains_key("/leg/body"));
    }
}
