//! The analyzer's read-and-decode path, compiled here from the analyzer's own source files so
//! the fuzz targets exercise exactly the code `analyzer` runs, without rerun or polars (the
//! analyzer is a bin-only crate; fuzz/README.md says why the files are included by path rather
//! than moved into a library).

#![allow(dead_code, clippy::neg_cmp_op_on_partial_ord)]

#[path = "../../analyzer/src/error.rs"]
pub mod error;
#[path = "../../analyzer/src/model_params.rs"]
pub mod model_params;
#[path = "../../analyzer/src/recording.rs"]
pub mod recording;

use std::path::Path;

use recorder::log_format::{META_ROBOT, META_SIM_TRUTH};

/// What `analyzer run.mcap` does with a file before the simulation: read it record by record,
/// check it is a leg recording, and turn its metadata into model parameters. Every error is a
/// value; a panic, an abort or a sanitizer report is a bug.
pub fn read_and_decode(bytes: &[u8]) {
    let path = Path::new("fuzz.mcap");
    let Ok(rec) = recording::Recording::from_bytes(path, bytes) else {
        return;
    };
    // Every error and loss description must format (they are what the user sees).
    let _ = format!("{:?}", rec.loss);
    if let Err(e) = rec.require_joints() {
        let _ = e.to_string();
    }
    for record in [META_ROBOT, META_SIM_TRUTH] {
        if let Some(values) = rec.metadata.get(record)
            && let Err(e) = model_params::ModelParams::from_metadata(values, record)
        {
            let _ = format!("{e:#}");
        }
    }
    // The columns stay consistent whatever the input: one entry per tick in each, finite
    // duties, sample times strictly increasing per joint.
    let n = rec.ticks.len();
    for j in 0..recording::JOINTS {
        assert_eq!(rec.ticks.sample_time_nanos[j].len(), n);
        assert_eq!(rec.ticks.duty[j].len(), n);
        assert_eq!(rec.ticks.counts[j].len(), n);
        assert!(rec.ticks.duty[j].iter().all(|d| d.is_finite()));
        assert!(
            rec.ticks.sample_time_nanos[j]
                .windows(2)
                .all(|w| w[0] < w[1])
        );
    }
}

/// What `recorder --config FILE` does before any pin: parse and validate.
pub fn parse_config(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    match recorder::Config::from_toml_str(text) {
        // A config that passed validation must survive its own round trip.
        Ok(config) => {
            let again = recorder::Config::from_toml_str(&config.to_toml_string())
                .expect("a validated config re-parses");
            assert_eq!(again, config);
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}
