//! Process-level tests of the `analyzer` binary. Index:
//!
//! - `simulate`: `analyzer simulate` — the paper's case against Table IV, the CSV layout, the
//!   models and the motor path, and the errors a user can make.

mod simulate;

use std::process::{Command, Output};

/// Runs the analyzer binary built by cargo with `args`.
pub fn analyzer(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_analyzer"))
        .args(args)
        .output()
        .expect("the analyzer binary runs")
}

/// The CSV rows of a successful run, parsed to numbers, with the header.
pub fn csv(output: &Output) -> (String, Vec<Vec<f64>>) {
    assert!(
        output.status.success(),
        "analyzer failed ({}): {}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let text = String::from_utf8(output.stdout.clone()).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_owned();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}
