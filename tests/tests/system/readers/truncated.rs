use minibot_tests::run;

use super::{count, golden_summary, sample_log};

#[test]
fn the_analyzer_recovers_from_the_cut_off_sample_what_the_independent_readers_read() {
    let file = sample_log("truncated");
    let out = run(
        "analyzer",
        &[file.to_str().unwrap(), "--json", "--no-rerun"],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "exit code; stderr: {stderr}");
    let golden_ticks = count(&golden_summary("truncated"), "/leg/joints");
    assert!(
        stderr.contains("truncated.mcap")
            && stderr.contains(&format!("recovered {golden_ticks} ticks")),
        "the warning names the file and what was recovered: {stderr}"
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("no JSON report ({e}); stderr: {stderr}"));
    assert_eq!(report["closed_cleanly"], false);
    // The complete chunks before the cut: the same ticks for our reader and the independent ones.
    assert_eq!(report["ticks"].as_u64(), Some(golden_ticks), "{report}");
}
