//! recorder (sim) → run.mcap → analyzer → report and .rrd, as a user runs them. Index:
//!
//! - `analyze`: the sim plant differs from the nominal model, so errors are non-zero but sane;
//!   with noise, jitter and quantisation off and the plant's own parameters the chain is exact
//!   to 1e-6 rad, also at `stiction` (the replay sub-steps as the sim does); the .rrd passes
//!   the real `rerun rrd verify`; the aligned table exports.
//! - `damaged`: cut-off and broken files: exit code 3 with what was recovered, `info`, `recover`.
//! - `fit`: `analyzer fit` recovers the sim plant's parameters within 5 % and its model predicts a
//!   second recording ≥ 3× better than the nominal; unexcited parameters are reported, not
//!   invented; bad input is a clear error.
//! - `join`: `recorder --split-secs` parts joined by `analyzer join` are the unsplit recording
//!   (messages byte for byte, metadata, attachments, report); wrong parts are named errors.

mod analyze;
mod damaged;
mod fit;
mod join;

use std::path::Path;

use minibot_tests::{ok, run};

/// Records `secs` of the sim leg with `extra` recorder options into `out`, on the sim's virtual
/// clock (as fast as it computes).
pub fn record(out: &Path, secs: f64, extra: &[&str]) {
    record_with(out, secs, &[&["--sim-fast"], extra].concat());
}

/// Records in real time: chunks are then flushed at the recorder's wall-clock flush interval,
/// as on the robot. Real-time runs get a 0.5 s watchdog (not the 0.1 s default, which is for a
/// Pi with nothing else to do): a loaded 2-core CI machine stalls a thread for 100 ms at times,
/// and a watchdog trip would fail the test without saying anything about what it tests.
pub fn record_with(out: &Path, secs: f64, extra: &[&str]) {
    let secs = secs.to_string();
    let config = recorder::Config {
        watchdog_timeout_secs: 0.5,
        ..recorder::Config::default()
    };
    let config_path = out.with_extension("config.toml");
    std::fs::write(&config_path, config.to_toml_string()).unwrap();
    let mut args = vec![
        "--out",
        out.to_str().unwrap(),
        "--config",
        config_path.to_str().unwrap(),
        "--backend",
        "sim",
        "--quiet",
        "--duration",
        &secs,
    ];
    args.extend_from_slice(extra);
    ok(&run("recorder", &args));
}

/// Runs the analyzer with `--json` and returns the parsed report and the exit code.
pub fn analyze_json(file: &Path, extra: &[&str]) -> (serde_json::Value, Option<i32>, String) {
    let mut args = vec![file.to_str().unwrap(), "--json"];
    args.extend_from_slice(extra);
    let out = run("analyzer", &args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let report = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "analyzer printed no JSON ({e}); status {}, stderr: {stderr}",
            out.status
        )
    });
    (report, out.status.code(), stderr)
}

/// The largest of a metric over the joints, e.g. `max_over_joints(&r["k_step"], "rmse_rad")`.
pub fn max_over_joints(section: &serde_json::Value, field: &str) -> f64 {
    section["joints"]
        .as_object()
        .unwrap()
        .values()
        .map(|j| j[field].as_f64().unwrap())
        .fold(0.0, f64::max)
}
