//! Invalid configs through the process boundary: each is rejected with one error naming the key
//! and the value, before any pin is touched (no pin log line) and before the output file exists.

use minibot_tests::scratch;

use super::{recorder, stderr};

/// The default config as TOML with the first line starting with `key =` replaced by `line`
/// (or `line` added at the top when there is none).
fn edited(key: &str, line: &str) -> String {
    let base = recorder::Config::default().to_toml_string();
    let mut done = false;
    let mut out: Vec<String> = base
        .lines()
        .map(|l| {
            if !done && l.split('=').next().map(str::trim) == Some(key) {
                done = true;
                line.to_owned()
            } else {
                l.to_owned()
            }
        })
        .collect();
    if !done {
        out.insert(0, line.to_owned());
    }
    out.join("\n")
}

#[test]
fn invalid_configs_are_rejected_before_any_pin() {
    // (case, key to replace, replacement, what the error must name)
    let cases = [
        (
            "pin reused",
            "in1_pin",
            "in1_pin = 12",
            vec!["12", "en_pin", "in1_pin"],
        ),
        (
            "reserved pin",
            "encoder_a_pin",
            "encoder_a_pin = 2",
            vec!["encoder_a_pin", "2"],
        ),
        (
            "CPR 0",
            "encoder_cycles_per_rev",
            "encoder_cycles_per_rev = 0",
            vec!["encoder_cycles_per_rev", "0"],
        ),
        (
            "duty limit > 1",
            "duty_limit",
            "duty_limit = 1.5",
            vec!["duty_limit", "1.5"],
        ),
        ("unknown key", "", "loop_rate = 500", vec!["loop_rate"]),
    ];
    for (case, key, line, names) in cases {
        let dir = scratch(&format!(
            "bad-config-{}",
            case.replace(' ', "-").replace('>', "gt")
        ));
        let cfg = dir.join("leg.toml");
        std::fs::write(&cfg, edited(key, line)).unwrap();
        let pins = dir.join("pins.log");
        let run = dir.join("run.mcap");
        let out = recorder()
            .args(["--duration", "1", "--profile", "sine"])
            .arg("--config")
            .arg(&cfg)
            .arg("--out")
            .arg(&run)
            .arg("--sim-pin-log")
            .arg(&pins)
            .output()
            .unwrap();
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{case}: {err}");
        assert_eq!(err.matches("recorder: error:").count(), 1, "{case}: {err}");
        assert!(err.contains("leg.toml"), "{case}: the file is named: {err}");
        for name in names {
            assert!(err.contains(name), "{case}: `{name}` missing from: {err}");
        }
        assert!(!pins.exists(), "{case}: a pin was touched");
        assert!(!run.exists(), "{case}: the output was created");
    }
}
