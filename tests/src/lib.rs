//! Helpers for the cross-crate tests in `tests/chain`: the workspace's binaries and a scratch
//! directory per test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A binary of the workspace, built by `cargo test --workspace` (or `cargo build`) beside the
/// test executable's `deps/` folder.
pub fn workspace_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps");
    let bin = dir.join(name);
    assert!(
        bin.exists(),
        "{} is not built; run the tests with `cargo test --workspace` (it builds every binary)",
        bin.display()
    );
    bin
}

/// Runs a workspace binary with `args`.
pub fn run(name: &str, args: &[&str]) -> Output {
    Command::new(workspace_bin(name))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Asserts success and returns stdout.
pub fn ok(output: &Output) -> String {
    assert!(
        output.status.success(),
        "failed with {}:\nstdout: {}\nstderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// A fresh scratch directory under the target dir, removed first if a previous run left it.
pub fn scratch(test: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target dir")
        .join("minibot-tests")
        .join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// The `rerun` CLI from the PyPI wheel `rerun-sdk` (scripts/setup.sh installs it).
pub fn rerun_cli() -> Command {
    Command::new("rerun")
}

/// The workspace root (where docs/ and the scripts live).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ is in the workspace")
        .to_owned()
}
