//! `analyzer RUN.mcap --mcap-out analysis.mcap`, read back by independent readers: Python's
//! `mcap` with the file's own protobuf schemas (tests/verify_analysis_mcap.py), and the real
//! `rerun mcap convert` + `rerun rrd verify`.

use std::process::Command;

use minibot_tests::{rerun_cli, run, scratch, workspace_root};

use super::record;

fn success(what: &str, out: &std::process::Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "{what} failed ({}): {text}",
        out.status
    );
    text
}

#[test]
fn the_analysis_file_decodes_converts_and_matches_the_report() {
    let dir = scratch("mcap_out");
    let input = dir.join("run.mcap");
    record(
        &input,
        2.0,
        &[
            "--profile",
            "chirp",
            "--amplitude",
            "0.4",
            "--frequency",
            "0.5",
            "--chirp-to",
            "3",
            "--sim-noise-counts",
            "1",
        ],
    );
    let analysis = dir.join("analysis.mcap");
    let out = run(
        "analyzer",
        &[
            input.to_str().unwrap(),
            "--json",
            "--no-rerun",
            "--horizon",
            "0.25",
            "--mcap-out",
            analysis.to_str().unwrap(),
        ],
    );
    let report_text = String::from_utf8_lossy(&out.stdout).into_owned();
    success("analyzer --mcap-out", &out);
    let report_path = dir.join("report.json");
    std::fs::write(&report_path, &report_text).unwrap();

    // Python: copied channels whole, one prediction per tick, RMSE from the file = the report's.
    let script = workspace_root().join("tests/verify_analysis_mcap.py");
    let checked = success(
        "verify_analysis_mcap.py",
        &Command::new("python3")
            .arg(&script)
            .args([&analysis, &input, &report_path])
            .output()
            .expect("python3 with mcap and mcap-protobuf-support (scripts/setup.sh)"),
    );
    assert!(checked.contains("/analysis/joints 1000"), "{checked}");
    assert!(checked.contains("largest RMSE difference"), "{checked}");

    // Rerun's converter reads it and the result verifies.
    let rrd = dir.join("analysis.rrd");
    success(
        "rerun mcap convert",
        &rerun_cli()
            .args(["mcap", "convert"])
            .arg(&analysis)
            .arg("-o")
            .arg(&rrd)
            .output()
            .expect("rerun CLI on PATH (pip install rerun-sdk==0.36.3)"),
    );
    success(
        "rerun rrd verify",
        &rerun_cli()
            .args(["rrd", "verify"])
            .arg(&rrd)
            .output()
            .unwrap(),
    );
    let printed = success(
        "rerun rrd print",
        &rerun_cli()
            .args(["rrd", "print"])
            .arg(&rrd)
            .output()
            .unwrap(),
    );
    for topic in ["/analysis/joints", "/analysis/tf", "/leg/joints"] {
        assert!(printed.contains(topic), "{topic} missing from the .rrd");
    }
}

#[test]
fn the_analysis_file_cannot_overwrite_its_input() {
    let dir = scratch("mcap_out_same");
    let input = dir.join("run.mcap");
    record(&input, 0.2, &[]);
    let before = std::fs::read(&input).unwrap();
    let out = run(
        "analyzer",
        &[
            input.to_str().unwrap(),
            "--no-rerun",
            "--mcap-out",
            input.to_str().unwrap(),
        ],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("--mcap-out") && stderr.contains("run.mcap"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(&input).unwrap(),
        before,
        "the input was touched"
    );
}
