//! The toolkit's process-level tests, one binary (each test binary links the recorder and the
//! analyzer's dependencies; one link instead of four). Select a group with a filter, e.g.
//! `cargo test -p minibot-tests --test system -- reliability::kill9`. Index:
//!
//! - `chain`: recorder (sim) → run.mcap → analyzer → report and .rrd, as a user runs them;
//!   damaged files; `analyzer fit`.
//! - `interop`: the URDFs against the kinematics, the Foxglove layout against the file format,
//!   `analyzer --mcap-out` read back by independent readers.
//! - `readers`: every sample log and a fresh recording read by Python's `mcap`, Node's
//!   `@mcap/core` and `rerun mcap convert`, none of which shares code with ours.
//! - `viewer`: a small analysis .rrd in the Rerun web viewer (its own `rerun --serve-web`) in
//!   headless Chromium: no page error, the plots drawn on the canvas.
//! - `reliability`: kill -9, a full disk, a wedged hardware call, a damaged-file corpus, bad
//!   configs, a soak.
//! - `rewrite`: the one copier of a recording's metadata and attachments, for the tests that
//!   rewrite a file.

mod chain;
mod interop;
mod readers;
mod reliability;
mod rewrite;
mod viewer;
