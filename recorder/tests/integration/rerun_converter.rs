//! Rerun's own MCAP converter (rerun-sdk 0.36.3's `rerun` CLI) turns a
//! recording into an .rrd that verifies, with the leg as real transforms.

use crate::common::*;

use std::process::Command;

fn rerun(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new("rerun")
        .args(args)
        .output()
        .expect("the `rerun` CLI must be installed: pip install rerun-sdk==0.36.3")
}

#[test]
fn rerun_converts_and_verifies_with_transforms() {
    let dir = temp_dir("rerun");
    let mcap = dir.join("run.mcap");
    let rrd = dir.join("run.rrd");
    run_ok(
        sim_fast()
            .args(["--profile", "sine", "--duration", "1"])
            .arg("--out")
            .arg(&mcap),
    );
    let conv = rerun(&[
        "mcap".as_ref(),
        "convert".as_ref(),
        mcap.as_os_str(),
        "-o".as_ref(),
        rrd.as_os_str(),
    ]);
    assert!(
        conv.status.success(),
        "convert: {}",
        String::from_utf8_lossy(&conv.stderr)
    );
    let verify = rerun(&["rrd".as_ref(), "verify".as_ref(), rrd.as_os_str()]);
    let text = String::from_utf8_lossy(&verify.stdout).to_string()
        + &String::from_utf8_lossy(&verify.stderr);
    assert!(
        verify.status.success() && text.contains("verified without error"),
        "verify: {text}"
    );
    let stats = rerun(&["rrd".as_ref(), "stats".as_ref(), rrd.as_os_str()]);
    let stats = String::from_utf8_lossy(&stats.stdout);
    for component in [
        "Transform3D:child_frame",
        "Transform3D:quaternion",
        "legjoints.LegJoints:message",
        "loopdiagnostics.LoopDiagnostics:message",
    ] {
        assert!(
            stats.contains(component),
            "{component} missing from:\n{stats}"
        );
    }
}
