use minibot_tests::{ok, rerun_cli, run, scratch};

use super::{analyze_json, max_over_joints, record};
use crate::rewrite::copy_metadata_and_attachments;

#[test]
fn nominal_model_errors_are_non_zero_finite_and_sane() {
    let dir = scratch("nominal");
    let file = dir.join("run.mcap");
    record(
        &file,
        3.0,
        &[
            "--profile",
            "sine",
            "--amplitude",
            "0.4",
            "--frequency",
            "1",
        ],
    );
    let rrd = dir.join("run.rrd");
    let (report, code, stderr) = analyze_json(
        &file,
        &["--horizon", "0.1", "--save", rrd.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(report["closed_cleanly"], true);
    assert!(report["ticks"].as_u64().unwrap() >= 1400, "{report}");
    let k_rmse = max_over_joints(&report["k_step"], "rmse_rad");
    let k_max = max_over_joints(&report["k_step"], "max_rad");
    // The plant's friction, armature, drop and masses differ from the nominal model by design.
    assert!(k_rmse > 1e-3, "a nominal model cannot be exact: {k_rmse}");
    // A tenth of a second ahead a model of the same leg stays within a few degrees, the foot
    // within a few centimetres, though the leg swings freely under gravity.
    assert!(
        k_max.is_finite() && k_max < 0.15,
        "0.1 s-ahead max error {k_max} rad"
    );
    let o4 = report["k_step"]["link_ends"]["O4"]["max_m"]
        .as_f64()
        .unwrap();
    assert!(o4.is_finite() && o4 > 0.0 && o4 < 0.05, "foot error {o4} m");
    // Open loop the error grows until it leaves the threshold: that is why the k-step figure is
    // the one to read.
    let spans = report["open_loop_span"]["joints"].as_object().unwrap();
    assert!(
        spans.values().any(|s| s["exceeded"] == true),
        "no joint's open loop left 0.1 rad in 3 s: {spans:?}"
    );
    // Without a viewer the open loop is predicted only until every joint has left the
    // threshold; the figures are those of the whole open loop, to the bit.
    let (report_only, code, stderr) = analyze_json(&file, &["--horizon", "0.1", "--no-rerun"]);
    assert_eq!(code, Some(0), "{stderr}");
    for section in ["open_loop_span", "k_step", "diagnosis"] {
        assert_eq!(report_only[section], report[section], "{section}");
    }
    // The real rerun CLI accepts what we wrote.
    let verify = rerun_cli()
        .args(["rrd", "verify", rrd.to_str().unwrap()])
        .output()
        .expect("rerun CLI on PATH (pip install rerun-sdk==0.36.3)");
    assert!(
        verify.status.success(),
        "rerun rrd verify: {}{}",
        String::from_utf8_lossy(&verify.stdout),
        String::from_utf8_lossy(&verify.stderr)
    );
    // And it holds the entities the blueprint lays out.
    let print = rerun_cli()
        .args(["rrd", "print", rrd.to_str().unwrap()])
        .output()
        .unwrap();
    let listing = String::from_utf8_lossy(&print.stdout);
    for entity in [
        "/joints/knee/angle ",
        "/joints/hip_roll/error ",
        "/duty ",
        "/open_loop ",
        "/leg/measured",
        "/leg/predicted",
    ] {
        assert!(
            listing.contains(entity),
            "{entity} missing from the .rrd:\n{}",
            &listing[..listing.len().min(2000)]
        );
    }
}

#[test]
fn with_the_plants_own_parameters_the_chain_is_exact() {
    // Noise, jitter and quantisation off; the analyzer simulates with the sim plant's true
    // parameters from the file. Any timing, hold or unit slip between recorder and analyzer
    // would show here.
    let dir = scratch("ideal");
    let file = dir.join("run.mcap");
    record(
        &file,
        2.0,
        &["--profile", "chirp", "--amplitude", "0.5", "--sim-ideal"],
    );
    let (report, code, stderr) = analyze_json(&file, &["--true-params", "--no-rerun"]);
    assert_eq!(code, Some(0), "{stderr}");
    for section in ["k_step", "open_loop_span"] {
        let worst = max_over_joints(&report[section], "max_rad");
        assert!(worst < 1e-6, "{section}: max error {worst:e} rad");
    }
    assert_whole_open_loop_within(&report);
    // And the nominal model on the same file is measurably off.
    let (nominal, _, _) = analyze_json(&file, &["--no-rerun"]);
    assert!(max_over_joints(&nominal["open_loop_span"], "max_rad") > 1e-3);
}

#[test]
fn with_a_sticking_plant_the_replay_steps_as_the_sim_does() {
    // The `stiction` level is integrated in sub-steps of T_s/4, not one step per tick
    // (`Plant::substep_secs`). The sim leg and the analyzer's replay must cut the ticks the same
    // way: with the plant's own parameters, the open loop then follows the recording exactly.
    // (Regression: T_s became 2 ms with the sub-step; a side that stepped once per 2 ms tick
    // would be off by 1.4e-3 rad here, measured with the replay stepping once per tick.)
    let dir = scratch("ideal-stiction");
    let file = dir.join("run.mcap");
    record(
        &file,
        2.0,
        &[
            "--profile",
            "chirp",
            "--amplitude",
            "0.5",
            "--sim-ideal",
            "--sim-friction",
            "stiction",
        ],
    );
    let (report, code, stderr) = analyze_json(&file, &["--true-params", "--no-rerun"]);
    assert_eq!(code, Some(0), "{stderr}");
    let worst = max_over_joints(&report["open_loop_span"], "max_rad");
    assert!(worst < 1e-6, "open loop: max error {worst:e} rad");
    assert_whole_open_loop_within(&report);
}

/// Every joint's open loop stayed within the threshold over the whole recording (so its span's
/// figures are the whole open loop's).
fn assert_whole_open_loop_within(report: &serde_json::Value) {
    let duration = report["duration_s"].as_f64().unwrap();
    for (joint, span) in report["open_loop_span"]["joints"].as_object().unwrap() {
        assert_eq!(span["exceeded"], false, "{joint}: {span}");
        assert_eq!(span["within_s"].as_f64(), Some(duration), "{joint}: {span}");
    }
}

#[test]
fn the_aligned_table_exports_to_csv_and_parquet() {
    let dir = scratch("export");
    let file = dir.join("run.mcap");
    record(&file, 1.0, &["--profile", "step", "--amplitude", "0.3"]);
    let csv = dir.join("aligned.csv");
    let parquet = dir.join("aligned.parquet");
    for path in [&csv, &parquet] {
        ok(&run(
            "analyzer",
            &[
                file.to_str().unwrap(),
                "--no-rerun",
                "--export",
                path.to_str().unwrap(),
            ],
        ));
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time_s");
    assert!(header.iter().any(|h| h.ends_with("_error_rad")));
    assert!(header.contains(&"o4_z_predicted_m"));
    assert!(lines.count() >= 490);
    let bytes = std::fs::read(&parquet).unwrap();
    assert_eq!(&bytes[..4], b"PAR1");
}

/// 131.072 s at 1 kHz: two of the analysis's segments, and exactly two of the reader's blocks
/// (65 536 ticks each), so that in a copy with the metadata last both blocks are handed over
/// before it.
fn record_two_blocks(file: &std::path::Path) {
    record(
        file,
        131.072,
        &["--rate", "1000", "--profile", "sine", "--amplitude", "0.4"],
    );
}

/// Regression (issue 15, flat memory): the report alone (`--no-rerun`, no per-tick file) is
/// read in blocks and summed segment by segment; it is the report of the path that keeps every
/// column, to the bit. A file whose metadata comes after ticks (the recorder writes it first;
/// another writer may not) is reported the same: the blocks before the metadata wait for it.
#[test]
fn the_report_read_in_blocks_is_the_report_with_every_column_kept() {
    let dir = scratch("blocks");
    let file = dir.join("run.mcap");
    record_two_blocks(&file);
    let (in_blocks, code, stderr) = analyze_json(&file, &["--no-rerun", "-v"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(
        stderr.contains("stage_secs read_simulate_align_metrics="),
        "not read in blocks: {stderr}"
    );
    assert_eq!(in_blocks["ticks"], 2 * 65_536, "{in_blocks}");
    let csv = dir.join("aligned.csv");
    let (kept, code, stderr) = analyze_json(
        &file,
        &["--no-rerun", "-v", "--export", csv.to_str().unwrap()],
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("stage_secs read="), "read whole: {stderr}");
    assert_eq!(in_blocks, kept);

    // The metadata after the first block, and after both.
    let bytes = std::fs::read(&file).unwrap();
    for after in [70_000, usize::MAX] {
        let late = dir.join(format!("metadata-after-{after}.mcap"));
        std::fs::write(&late, with_metadata_after(&bytes, after)).unwrap();
        let (mut late_report, code, stderr) = analyze_json(&late, &["--no-rerun"]);
        assert_eq!(code, Some(0), "{stderr}");
        assert_eq!(late_report["file"], late.to_str().unwrap());
        late_report["file"] = in_blocks["file"].clone();
        assert_eq!(late_report, in_blocks, "metadata after {after} messages");
    }
}

/// Regression (issue 15, flat memory for `--save`): the viewer's rows are kept within their
/// budgets as the file is read in blocks; the .rrd is the one written from every column kept,
/// as the real rerun CLI compares them, but for the open loop (drawn ~10 s past the spans, the
/// whole file when a per-tick file is written) and the diagnosis log's note of where it stops.
/// Also for a file whose metadata comes late.
#[test]
fn the_rrd_read_in_blocks_is_the_rrd_with_every_column_kept() {
    let dir = scratch("blocks-rrd");
    let file = dir.join("run.mcap");
    record_two_blocks(&file);
    let save = |input: &std::path::Path, rrd: &str, extra: &[&str]| {
        let rrd = dir.join(rrd);
        let mut args = vec!["-v", "--save", rrd.to_str().unwrap()];
        args.extend_from_slice(extra);
        let (report, code, stderr) = analyze_json(input, &args);
        assert_eq!(code, Some(0), "{stderr}");
        (report, stderr, rrd)
    };
    let (in_blocks, stderr, blocks_rrd) = save(&file, "blocks.rrd", &[]);
    assert!(
        stderr.contains("stage_secs read_simulate_align_metrics="),
        "not read in blocks: {stderr}"
    );
    let csv = dir.join("aligned.csv");
    let (kept, stderr, kept_rrd) = save(&file, "kept.rrd", &["--export", csv.to_str().unwrap()]);
    assert!(stderr.contains("stage_secs read="), "read whole: {stderr}");
    for section in ["k_step", "diagnosis", "open_loop_span"] {
        assert_eq!(in_blocks[section], kept[section], "{section}");
    }
    let without_open_loop = |rrd: &std::path::Path| {
        let out = rrd.with_extension("closed.rrd");
        let filter = rerun_cli()
            .args(["rrd", "filter", "--drop-entity", "/open_loop"])
            .args(["--drop-entity", "/diagnosis"])
            .arg(rrd)
            .arg("-o")
            .arg(&out)
            .output()
            .expect("rerun CLI on PATH (pip install rerun-sdk==0.36.3)");
        assert!(filter.status.success(), "{filter:?}");
        out
    };
    assert_same_rrd(
        &without_open_loop(&blocks_rrd),
        &without_open_loop(&kept_rrd),
    );

    // The metadata after the first block: the blocks wait for it, the same .rrd.
    let late = dir.join("metadata-after-70000.mcap");
    std::fs::write(
        &late,
        with_metadata_after(&std::fs::read(&file).unwrap(), 70_000),
    )
    .unwrap();
    let (_, _, late_rrd) = save(&late, "late.rrd", &[]);
    assert_same_rrd(&blocks_rrd, &late_rrd);
}

/// The recordings in two .rrd files are the same data (`rerun rrd compare --unordered`: the
/// row ids and the blueprint's view ids are new in every run).
fn assert_same_rrd(a: &std::path::Path, b: &std::path::Path) {
    let compare = rerun_cli()
        .args(["rrd", "compare", "--unordered"])
        .args([a, b])
        .output()
        .expect("rerun CLI on PATH (pip install rerun-sdk==0.36.3)");
    let said = String::from_utf8_lossy(&compare.stderr);
    assert!(
        compare.status.success(),
        "{} and {} differ: {}",
        a.display(),
        b.display(),
        &said[..said.len().min(4000)]
    );
}

/// `bytes` rewritten through the mcap writer with its metadata and attachments after the first
/// `messages` messages (all of them, at most).
fn with_metadata_after(bytes: &[u8], messages: usize) -> Vec<u8> {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut w = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .create(&mut out)
        .unwrap();
    let write_metadata = |w: &mut mcap::Writer<_>| copy_metadata_and_attachments(bytes, w, |_| {});
    let mut written = 0;
    for message in mcap::MessageStream::new(bytes).unwrap() {
        if written == messages {
            write_metadata(&mut w);
        }
        w.write(&message.unwrap()).unwrap();
        written += 1;
    }
    if written < messages {
        write_metadata(&mut w);
    }
    w.finish().unwrap();
    drop(w);
    out.into_inner()
}
