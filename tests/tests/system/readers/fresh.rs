use minibot_tests::{ok, run, scratch};

use super::rerun::assert_converts_with_leg_transforms;
use super::{assert_same_summary, count, node_summary, python_summary};

#[test]
fn a_fresh_recording_reads_the_same_in_python_node_and_rerun() {
    let dir = scratch("readers-fresh");
    let file = dir.join("run.mcap");
    // Real defaults (clock now, seed 1, 500 Hz), on the virtual clock so the test is quick.
    ok(&run(
        "recorder",
        &[
            "--out",
            file.to_str().unwrap(),
            "--backend",
            "sim",
            "--sim-fast",
            "--quiet",
            "--duration",
            "2",
            "--profile",
            "sine",
            "--amplitude",
            "0.4",
        ],
    ));
    // Each reader also checks its counts against the file's Statistics record.
    let python = python_summary(&file);
    assert_same_summary(&file, "@mcap/core", &node_summary(&file), &python);
    assert_eq!(python["complete"], true, "{python}");
    assert_eq!(count(&python, "/leg/joints"), 1000, "2 s at 500 Hz");
    assert!(count(&python, "/tf") > 0 && count(&python, "/leg/loop") > 0);
    for record in ["recorder", "robot", "calibration", "run_end"] {
        assert!(
            python["metadata"]
                .as_array()
                .unwrap()
                .contains(&record.into()),
            "metadata {record} missing: {python}"
        );
    }
    assert_converts_with_leg_transforms(&file, &dir.join("run.rrd"), count(&python, "/tf"));
}
