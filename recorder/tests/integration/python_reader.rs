//! The independent reader: PyPI `mcap` + `mcap-protobuf-support` decode every
//! message with the schema stored in the file.

use crate::common::*;

#[test]
fn python_mcap_reader_decodes_every_message() {
    let dir = temp_dir("python");
    let out = dir.join("run.mcap");
    run_ok(
        sim_fast()
            .args(["--profile", "chirp", "--amplitude", "0.4"])
            .args(["--duration", "2", "--sim-noise-counts", "0.3"])
            .arg("--out")
            .arg(&out),
    );
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/verify_mcap.py");
    let res = std::process::Command::new("python3")
        .arg(script)
        .arg(&out)
        .output()
        .expect("python3 must be installed (see scripts: pip install mcap mcap-protobuf-support)");
    let stdout = String::from_utf8_lossy(&res.stdout);
    assert!(
        res.status.success(),
        "verify_mcap.py failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&res.stderr)
    );
    // 1000 ticks, 50 transforms (the default 25 Hz), 20 loop windows.
    assert!(stdout.contains("/leg/joints 1000"), "{stdout}");
    assert!(stdout.contains("/tf 50"), "{stdout}");
    assert!(stdout.contains("/leg/loop 20"), "{stdout}");
}
