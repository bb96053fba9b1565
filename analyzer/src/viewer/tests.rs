use std::collections::BTreeMap;

use dynamics::{LegParams, SpatialLeg};
use rerun::log::{Chunk, LogMsg};

use super::*;
use crate::analysis::{AnalysisOptions, OpenLoopExtent, ViewerRowsOptions};
use crate::analysis::{PlotRow, ViewerRows};
use crate::metrics;

/// `n` ticks at 500 Hz; the open loop drawn for `open_loop_ticks` of them, the leg at 100 Hz.
fn tiny_analysis(n: usize) -> Analysis {
    tiny_analysis_drawn(n, n)
}

fn tiny_analysis_drawn(n: usize, open_loop_ticks: usize) -> Analysis {
    let model = SpatialLeg::new(LegParams::si());
    let wave =
        |phase: f64| -> Vec<f64> { (0..n).map(|k| (k as f64 * 0.01 + phase).sin()).collect() };
    let measured: [Vec<f64>; JOINT_COUNT] = [wave(0.0), wave(1.0), wave(2.0)];
    let predicted: [Vec<f64>; JOINT_COUNT] = [wave(0.1), wave(1.1), wave(2.1)];
    let m_ref: [&[f64]; JOINT_COUNT] = [&measured[0], &measured[1], &measured[2]];
    let p_ref: [&[f64]; JOINT_COUNT] = [&predicted[0], &predicted[1], &predicted[2]];
    let stats = metrics::compute(&model, m_ref, p_ref);
    let time_secs: Vec<f64> = (0..n).map(|k| k as f64 * 0.002).collect();
    let open_loop_span = metrics::open_loop_spans(&time_secs, m_ref, p_ref, 0.1);
    let duty = [wave(0.5), wave(0.6), wave(0.7)];
    let diagnosis = crate::diagnosis::diagnose(
        &time_secs,
        [&duty[0], &duty[1], &duty[2]],
        m_ref,
        p_ref,
        &[0],
        [1e-3; JOINT_COUNT],
    );
    let log_time_nanos: Vec<i64> = (0..n as i64)
        .map(|k| 5_000_000_000 + k * 2_000_000)
        .collect();
    let viewer = ViewerRowsOptions {
        leg_ticks_per_frame: 5,
    };
    let mut rows = ViewerRows::new(viewer);
    for k in 0..n {
        rows.push_tick(k, log_time_nanos[k], || PlotRow {
            measured_q_rad: std::array::from_fn(|j| measured[j][k]),
            predicted_q_rad: std::array::from_fn(|j| predicted[j][k]),
            duty: std::array::from_fn(|j| duty[j][k] as f32),
        });
    }
    for k in 0..open_loop_ticks {
        let q = std::array::from_fn(|j| predicted[j][k]);
        rows.open_loop.push(k, time_secs[k], log_time_nanos[k], q);
    }
    Analysis {
        joint_names: ["hip_roll".into(), "hip_pitch".into(), "knee".into()],
        ticks: n,
        duration_secs: (n.max(1) - 1) as f64 * 0.002,
        log_time_nanos,
        time_secs,
        duty: duty.map(|d| d.iter().map(|&x| x as f32).collect()),
        measured_q_rad: measured,
        open_loop_q_rad: Some(predicted.clone()),
        horizon_q_rad: Some(predicted),
        horizon_window_starts: vec![0],
        open_loop_span,
        horizon: stats,
        diagnosis,
        viewer_rows: Some(rows),
        options: AnalysisOptions {
            horizon_secs: 0.5,
            state_fit_secs: 0.05,
            open_loop: OpenLoopExtent::Whole,
            keep_columns: true,
            viewer: Some(viewer),
        },
        model,
    }
}

/// Rows per entity and the timelines each entity's chunks carry.
fn logged(msgs: Vec<LogMsg>) -> BTreeMap<String, (usize, Vec<String>)> {
    let mut rows: BTreeMap<String, (usize, Vec<String>)> = BTreeMap::new();
    for msg in msgs {
        if let LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
            let entry = rows.entry(chunk.entity_path().to_string()).or_default();
            entry.0 += chunk.num_rows();
            for t in chunk.timelines().keys() {
                if !entry.1.contains(&t.to_string()) {
                    entry.1.push(t.to_string());
                }
            }
        }
    }
    rows
}

const OPTIONS: ViewerOptions = ViewerOptions {
    wall_offset_nanos: Some(1_700_000_000_000_000_000),
};

#[test]
fn logs_each_plot_as_one_entity_on_both_timelines_and_the_leg_at_its_rate() {
    let a = tiny_analysis(1000);
    let (rec, storage) = rerun::RecordingStreamBuilder::new("test").memory().unwrap();
    log_analysis(&rec, &a, None, &OPTIONS).unwrap();
    rec.flush_blocking().unwrap();
    let rows = logged(storage.take());
    for j in ["hip_roll", "hip_pitch", "knee"] {
        for leaf in ["angle", "error"] {
            let (n, timelines) = &rows[&format!("/joints/{j}/{leaf}")];
            // One row per tick, plus the static styling row.
            assert_eq!(*n, 1001, "{j}/{leaf}: {rows:?}");
            assert!(
                timelines.contains(&TIMELINE_TIME.to_owned()),
                "{timelines:?}"
            );
            assert!(
                timelines.contains(&TIMELINE_WALL.to_owned()),
                "{timelines:?}"
            );
        }
    }
    assert_eq!(rows["/duty"].0, 1001);
    // The open loop too: 1000 ticks are within its quarter of the row budget.
    assert_eq!(rows["/open_loop"].0, 1001);
    // 1000 ticks at 500 Hz over 2 s: the leg at 100 Hz is every 5th tick (200 rows) + style.
    assert_eq!(rows["/leg/measured"].0, 201, "{rows:?}");
    assert_eq!(rows["/leg/predicted"].0, 201);
    assert!(rows.contains_key("/leg/body"));
    // The residual diagnosis: one text log entry per joint.
    assert_eq!(rows["/diagnosis"].0, 3, "{rows:?}");
}

#[test]
fn an_open_loop_drawn_for_part_of_the_run_is_plotted_that_far_and_says_where_it_stops() {
    let mut a = tiny_analysis_drawn(1000, 400);
    a.options.open_loop = OpenLoopExtent::Drawn;
    let (rec, storage) = rerun::RecordingStreamBuilder::new("test").memory().unwrap();
    log_analysis(&rec, &a, None, &OPTIONS).unwrap();
    rec.flush_blocking().unwrap();
    let rows = logged(storage.take());
    // The 400 ticks drawn + style; the other plots keep every tick.
    assert_eq!(rows["/open_loop"].0, 401, "{rows:?}");
    assert_eq!(rows["/joints/knee/angle"].0, 1001);
    // The three joints' diagnoses and where the open loop stops (tick 399 at 2 ms: 0.8 s).
    assert_eq!(rows["/diagnosis"].0, 4, "{rows:?}");
    let note = open_loop_note(&a).unwrap().unwrap();
    assert!(
        note.starts_with("open loop drawn to 0.8 s of 2.0 s"),
        "{note}"
    );
    // Drawn to the end, there is nothing to say.
    assert_eq!(open_loop_note(&tiny_analysis(1000)).unwrap(), None);
}

#[test]
fn without_the_clock_offset_there_is_only_the_time_since_start() {
    let a = tiny_analysis(10);
    let (rec, storage) = rerun::RecordingStreamBuilder::new("test").memory().unwrap();
    let options = ViewerOptions {
        wall_offset_nanos: None,
    };
    log_analysis(&rec, &a, None, &options).unwrap();
    rec.flush_blocking().unwrap();
    let rows = logged(storage.take());
    assert_eq!(rows["/joints/knee/angle"].1, [TIMELINE_TIME]);
}

#[test]
fn the_nominal_model_is_drawn_beside_the_fitted_one() {
    let a = tiny_analysis(10);
    let plots = joint_plots(&a, Some(&a), 1).unwrap();
    let names = |leaf: &str| -> Vec<String> {
        plots
            .iter()
            .find(|p| p.leaf == leaf)
            .unwrap()
            .lines
            .iter()
            .map(|l| l.name.clone())
            .collect()
    };
    assert_eq!(
        names("angle"),
        ["measured", "fitted model", "nominal model"]
    );
    assert_eq!(names("error"), ["fitted model", "nominal model"]);
    let plain = joint_plots(&a, None, 1).unwrap();
    assert_eq!(plain[0].lines.len(), 2);
    assert_eq!(plain[1].lines.len(), 1);
}

fn line(values: &[f64]) -> Line {
    Line {
        name: String::new(),
        color: [0, 0, 0],
        values: values.to_vec(),
    }
}

#[test]
fn a_joint_at_rest_gets_a_readable_range_and_a_moving_one_its_own() {
    // At rest: values within 1e-13 of zero give the minimum span about their middle.
    let [lo, hi] = y_range(&[line(&[0.0, 1e-13, -1e-13])], ANGLE_RANGE);
    assert!((hi - lo - ANGLE_RANGE.min_span).abs() < 1e-12, "{lo} {hi}");
    assert!(lo.abs() - hi.abs() < 1e-12);
    // Moving: the data's range, 5 % padding each side, over every line of the plot.
    let [lo, hi] = y_range(&[line(&[-0.4, 0.2]), line(&[0.4])], ANGLE_RANGE);
    assert!(
        (lo + 0.44).abs() < 1e-12 && (hi - 0.44).abs() < 1e-12,
        "{lo} {hi}"
    );
    // Non-finite values are ignored; no values at all give the minimum span about zero.
    let [lo, hi] = y_range(&[line(&[f64::NAN, 1.0, f64::INFINITY])], ERROR_RANGE);
    assert!(
        (lo - 0.995).abs() < 1e-12 && (hi - 1.005).abs() < 1e-12,
        "{lo} {hi}"
    );
    assert_eq!(y_range(&[], ERROR_RANGE), [-0.005, 0.005]);
}

#[test]
fn the_blueprint_sets_ranges_camera_grid_and_the_default_timeline() {
    let a = tiny_analysis(100);
    let (rec, storage) = rerun::RecordingStreamBuilder::new("test").memory().unwrap();
    blueprint::send(&rec, &a, None).unwrap();
    rec.flush_blocking().unwrap();
    let mut paths: Vec<String> = Vec::new();
    let mut activated = false;
    for msg in storage.take() {
        match msg {
            LogMsg::ArrowMsg(_, arrow) => {
                let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
                paths.push(chunk.entity_path().to_string());
            }
            LogMsg::BlueprintActivationCommand(cmd) => activated = cmd.make_active,
            LogMsg::SetStoreInfo(_) => {}
        }
    }
    assert!(activated);
    let count = |suffix: &str| paths.iter().filter(|p| p.ends_with(suffix)).count();
    // Three joints × (angle, error), the duty and the open loop: 8 plots, 7 with a fixed range.
    assert_eq!(count("/ScalarAxis"), 7, "{paths:?}");
    assert_eq!(count("/EyeControls3D"), 1);
    assert_eq!(count("/LineGrid3D"), 1);
    // 6 joint plots, duty, open loop, the leg and the residual diagnosis.
    assert_eq!(count("/ViewContents"), 10);
    assert!(paths.iter().any(|p| p == "/time_panel"));
    assert!(paths.iter().any(|p| p == "/viewport"));
}
