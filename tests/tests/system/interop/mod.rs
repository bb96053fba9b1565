//! Interop with the viewers: the URDFs against the kinematics, the Foxglove layout against the
//! file format, `analyzer --mcap-out` read back by independent readers. Index:
//!
//! - `urdf`: `recorder urdf [--robot]` parsed with urdf-rs; its joints composed at random angles
//!   land on `SpatialLeg::link_ends` / `Quadruped::link_ends_in_body`; the recording attaches it.
//! - `layout`: every message path of docs/foxglove/minibot-layout.json names a topic and a field
//!   that the recorder or `--mcap-out` writes.
//! - `mcap_out`: the analysis file decodes in Python's `mcap`, converts with `rerun mcap convert`,
//!   verifies with `rerun rrd verify`, and its error channel gives the report's RMSE.

mod layout;
mod mcap_out;
mod urdf;

use std::path::Path;

use minibot_tests::{ok, run};

/// Records `secs` of the sim leg on the virtual clock into `out`.
pub fn record(out: &Path, secs: f64, extra: &[&str]) {
    let secs = secs.to_string();
    let mut args = vec![
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "sim",
        "--quiet",
        "--sim-fast",
        "--duration",
        &secs,
    ];
    args.extend_from_slice(extra);
    ok(&run("recorder", &args));
}
