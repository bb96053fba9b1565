//! Any text through the recorder's config parser and validation. Seed: `recorder default-config`.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| minibot_fuzz::parse_config(data));
