use std::path::Path;
use std::process::Command;

use minibot_tests::scratch;

use super::sample_log;

/// Runs a reader that must fail and returns its stderr.
fn failure(mut cmd: Command, what: &str) -> String {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {what}: {e}"));
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{what} must fail: {stderr}");
    stderr
}

#[test]
fn both_readers_name_the_file_channel_and_message_they_cannot_decode() {
    let dir = scratch("readers-spoiled");
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (how, reason) in [
        ("unknown-field", "fields outside the schema: #111"),
        ("cut-short", "does not decode"),
    ] {
        // PyPI mcap's own writer copies the first messages of a sample log, one spoiled.
        let file = dir.join(format!("{how}.mcap"));
        let made = Command::new("python3")
            .arg(here.join("py/spoil_mcap.py"))
            .arg(sample_log("step"))
            .arg(&file)
            .arg(how)
            .output()
            .unwrap();
        assert!(
            made.status.success(),
            "{}",
            String::from_utf8_lossy(&made.stderr)
        );
        let mut py = Command::new("python3");
        py.arg(here.join("py/read_mcap.py")).arg(&file);
        let mut js = Command::new("node");
        js.arg(here.join("js/read_mcap.mjs")).arg(&file);
        for err in [failure(py, "read_mcap.py"), failure(js, "read_mcap.mjs")] {
            for part in [
                &format!("{how}.mcap"),
                "channel /leg/joints message #2",
                reason,
            ] {
                assert!(err.contains(part), "{how}: {part:?} not in {err:?}");
            }
        }
    }
}
