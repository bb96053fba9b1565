//! Config parsing and validation: each rejected case names its key and value.

use recorder::{Config, ConfigError};

fn with(edit: &str) -> String {
    // The default config as TOML, with one line replaced or appended.
    let base = Config::default().to_toml_string();
    let key = edit.split('=').next().unwrap().trim();
    let mut found = false;
    let mut out: Vec<String> = base
        .lines()
        .map(|l| {
            if !found && l.split('=').next().map(str::trim) == Some(key) {
                found = true;
                edit.to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    if !found {
        out.insert(0, edit.to_string());
    }
    out.join("\n")
}

#[test]
fn default_config_round_trips_and_validates() {
    let text = Config::default().to_toml_string();
    let parsed = Config::from_toml_str(&text).unwrap();
    assert_eq!(parsed, Config::default());
    // The default BCM map.
    let pins: Vec<[u8; 5]> = parsed
        .joints
        .iter()
        .map(|j| {
            [
                j.en_pin,
                j.in1_pin,
                j.in2_pin,
                j.encoder_a_pin,
                j.encoder_b_pin,
            ]
        })
        .collect();
    assert_eq!(
        pins,
        vec![
            [12, 22, 23, 5, 6],
            [13, 24, 25, 16, 17],
            [18, 20, 21, 26, 27]
        ]
    );
    assert_eq!(parsed.loop_rate_hz, 500.0);
    assert!(parsed.flush_interval_secs <= 0.5);
    // Pololu "64 CPR" = 16 cycles: 3200 counts per output rev at 50:1.
    assert_eq!(parsed.joints[0].counts_per_output_rev(), 3200.0);
}

#[test]
fn empty_file_is_the_default() {
    assert_eq!(Config::from_toml_str("").unwrap(), Config::default());
}

#[test]
fn unknown_key_is_rejected_with_its_name() {
    let err = Config::from_toml_str("loop_rate = 500\n").unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("loop_rate"), "{msg}");
    let err = Config::from_toml_str(&with("en_pn = 12")).unwrap_err();
    assert!(err.to_string().contains("en_pn"), "{err}");
}

#[test]
fn reused_pin_names_both_keys() {
    let mut c = Config::default();
    c.joints[2].encoder_b_pin = 22; // M1's IN1
    assert_eq!(
        c.validate().unwrap_err(),
        ConfigError::PinReused {
            pin: 22,
            first_key: "joints[0].in1_pin".into(),
            second_key: "joints[2].encoder_b_pin".into()
        }
    );
}

#[test]
fn reserved_pins_are_rejected() {
    for pin in [0u8, 1, 2, 3, 14, 15] {
        let mut c = Config::default();
        c.joints[1].in2_pin = pin;
        match c.validate().unwrap_err() {
            ConfigError::PinReserved { key, pin: p, .. } => {
                assert_eq!((key.as_str(), p), ("joints[1].in2_pin", pin))
            }
            other => panic!("pin {pin}: {other:?}"),
        }
    }
    let mut c = Config::default();
    c.joints[0].en_pin = 28;
    assert!(matches!(
        c.validate(),
        Err(ConfigError::PinOutOfRange { pin: 28, .. })
    ));
}

#[test]
fn encoder_cycles_zero_is_rejected() {
    let mut c = Config::default();
    c.joints[2].encoder_cycles_per_rev = 0;
    let err = c.validate().unwrap_err();
    assert!(
        err.to_string().contains("joints[2].encoder_cycles_per_rev"),
        "{err}"
    );
}

#[test]
fn duty_limit_must_be_in_zero_one() {
    for bad in [0.0, -0.1, 1.01, f64::NAN] {
        let c = Config {
            duty_limit: bad,
            ..Config::default()
        };
        let err = c.validate().unwrap_err();
        assert!(
            matches!(err, ConfigError::FractionOutOfRange { ref key, .. } if key == "duty_limit"),
            "{bad}: {err}"
        );
    }
    for good in [1.0, 0.01] {
        let c = Config {
            duty_limit: good,
            ..Config::default()
        };
        c.validate().unwrap();
    }
}

#[test]
fn loop_rate_must_be_in_zero_to_1khz() {
    for bad in [0.0, -5.0, 1000.5, f64::INFINITY] {
        let c = Config {
            loop_rate_hz: bad,
            ..Config::default()
        };
        assert!(
            matches!(c.validate(), Err(ConfigError::LoopRateOutOfRange { .. })),
            "{bad}"
        );
    }
    Config {
        loop_rate_hz: 1000.0,
        ..Config::default()
    }
    .validate()
    .unwrap();
}

#[test]
fn joint_count_must_be_three() {
    let mut c = Config::default();
    c.joints.pop();
    assert_eq!(
        c.validate(),
        Err(ConfigError::JointCount {
            expected: 3,
            found: 2
        })
    );
}

#[test]
fn parse_error_in_a_value_mentions_the_value_type() {
    let err = Config::from_toml_str("duty_limit = \"high\"\n").unwrap_err();
    assert!(matches!(err, ConfigError::Parse(_)), "{err}");
}

#[test]
fn encoder_decoding_is_one_of_x4_x2_x1_and_counts_per_rad_follow() {
    let text = Config::default().to_toml_string().replacen(
        "encoder_decoding = \"x4\"",
        "encoder_decoding = \"x3\"",
        1,
    );
    let line = text.lines().position(|l| l.contains("x3")).unwrap() + 1;
    let err = Config::from_toml_str(&text).unwrap_err().to_string();
    assert!(
        err.contains(&format!("line {line}")) && err.contains("x3") && err.contains("`x1`"),
        "{err}"
    );
    let text = Config::default().to_toml_string().replacen(
        "encoder_decoding = \"x4\"",
        "encoder_decoding = \"x1\"",
        1,
    );
    let c = Config::from_toml_str(&text).unwrap();
    assert_eq!(c.joints[0].encoder_decoding, recorder::EncoderDecoding::X1);
    assert_eq!(c.joints[0].counts_per_output_rev(), 800.0);
    assert_eq!(c.joints[1].counts_per_output_rev(), 3200.0);
}

#[test]
fn the_event_buffer_is_a_power_of_two_the_kernel_keeps() {
    for bad in [0u32, 8, 1000, 2048] {
        let c = Config {
            event_buffer_size: bad,
            ..Config::default()
        };
        assert!(
            matches!(c.validate(), Err(ConfigError::EventBufferSize { value, .. }) if value == bad),
            "{bad}"
        );
    }
    for good in [16u32, 256, 1024] {
        Config {
            event_buffer_size: good,
            ..Config::default()
        }
        .validate()
        .unwrap();
    }
}

#[test]
fn the_zstd_level_is_one_zstd_has_and_defaults_to_19() {
    assert_eq!(Config::default().zstd_level, 19);
    for bad in [0u32, 23, 100] {
        let err = Config::from_toml_str(&with(&format!("zstd_level = {bad}")))
            .expect_err("out of zstd's range");
        let msg = err.to_string();
        assert!(
            msg.contains("zstd_level") && msg.contains(&bad.to_string()) && msg.contains("1..=22"),
            "{msg}"
        );
    }
    for good in [1u32, 3, 19, 22] {
        let c = Config::from_toml_str(&with(&format!("zstd_level = {good}"))).unwrap();
        assert_eq!(c.zstd_level, good);
    }
}

#[test]
fn soft_limits_default_to_the_legs_range_and_must_be_ordered() {
    // A joint table without the keys gets the defaults: 0.1 rad inside ±2.3, ±2.3, ±2.6.
    let text = Config::default()
        .to_toml_string()
        .lines()
        .filter(|l| !l.starts_with("min_q_rad") && !l.starts_with("max_q_rad"))
        .collect::<Vec<_>>()
        .join("\n");
    let c = Config::from_toml_str(&text).unwrap();
    assert_eq!(c.joints[2].max_q_rad, None);
    assert_eq!(c.soft_limits_rad(), [(-2.2, 2.2), (-2.2, 2.2), (-2.5, 2.5)]);
    let mut c = Config::default();
    c.joints[1].min_q_rad = Some(1.0);
    c.joints[1].max_q_rad = Some(0.5);
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("joints[1].min_q_rad") && e.contains("joints[1].max_q_rad") && e.contains("0.5"),
        "{e}"
    );
    c.joints[1].min_q_rad = Some(f64::NAN);
    assert!(matches!(c.validate(), Err(ConfigError::SoftLimits { .. })));
}

#[test]
fn hardware_pwm_needs_a_channel_of_its_own() {
    let mut c = Config::default();
    assert_eq!(
        c.pwm_modes(),
        [
            recorder::PwmMode::Hardware,
            recorder::PwmMode::Hardware,
            recorder::PwmMode::Software
        ],
        "12 → PWM0, 13 → PWM1; 18 would share PWM0 with 12"
    );
    // Asking for PWM0 on 18 leaves 12 (not asked) to software.
    c.joints[2].pwm = Some(recorder::PwmMode::Hardware);
    c.validate().unwrap();
    assert_eq!(c.pwm_modes()[0], recorder::PwmMode::Software);
    assert_eq!(c.pwm_modes()[2], recorder::PwmMode::Hardware);
    // Asking for it on both is refused, naming both.
    c.joints[0].pwm = Some(recorder::PwmMode::Hardware);
    let e = c.validate().unwrap_err().to_string();
    assert!(
        e.contains("joints[0].pwm") && e.contains("joints[2].pwm") && e.contains("PWM0"),
        "{e}"
    );
    let mut c = Config::default();
    c.joints[0].en_pin = 17;
    c.joints[1].encoder_b_pin = 4;
    c.joints[0].pwm = Some(recorder::PwmMode::Hardware);
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("joints[0].pwm") && e.contains("17"), "{e}");
    let e = Config::from_toml_str(&with("en_pin = 12\npwm = \"fast\""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("pwm") && e.contains("fast"), "{e}");
}

#[test]
fn realtime_protection_and_lock_keys_are_checked() {
    for (edit, key) in [
        ("[realtime]\npriority = 100", "realtime.priority"),
        ("[realtime]\ncpu = 5000", "realtime.cpu"),
        ("[protection]\nstall_duty = 0", "protection.stall_duty"),
        ("[protection]\nstall_secs = 0", "protection.stall_secs"),
        (
            "[protection]\ncurrent_limit_a = -1",
            "protection.current_limit_a",
        ),
        ("[protection]\nramp_secs = -0.1", "protection.ramp_secs"),
        (
            "[protection]\nlimit_decel_rad_s2 = 0",
            "protection.limit_decel_rad_s2",
        ),
        ("lock_path = \"\"", "lock_path"),
    ] {
        let e = Config::from_toml_str(edit).unwrap_err().to_string();
        assert!(e.contains(key), "{edit}: {e}");
    }
}
