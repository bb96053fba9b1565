//! Any bytes through the analyzer's reader: `Recording::from_bytes`, `require_joints` and the
//! metadata → model parameters step. Seeds: sample_logs/*.mcap and a fresh short recording
//! (scripts/fuzz.sh).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| minibot_fuzz::read_and_decode(data));
