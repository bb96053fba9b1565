//! End-to-end runs of the binary on the simulated leg, read back with the
//! crate's own reader.

use crate::common::Log;
use crate::common::*;

use minibot_log::JOINT_COUNT;
use minibot_log::*;
use recorder::Config;

#[test]
fn sim_run_writes_every_channel_metadata_and_attachment() {
    let dir = temp_dir("full");
    let out = dir.join("run.mcap");
    let pins = dir.join("pins.log");
    let res = run_ok(
        sim_fast()
            .args(["--profile", "sine"])
            .args([
                "--amplitude",
                "0.4,0.3,0.2",
                "--frequency",
                "2",
                "--duration",
                "1",
                "--sim-noise-counts",
                "0.3",
            ])
            .arg("--out")
            .arg(&out)
            .arg("--sim-pin-log")
            .arg(&pins),
    );
    // Not a terminal: no status line.
    assert!(!String::from_utf8_lossy(&res.stderr).contains('\r'));

    let log = Log::open(&out);
    assert!(!log.truncated);
    assert_eq!(log.joints.len(), 500);
    let cfg = Config::default();
    let mut moved = [false; JOINT_COUNT];
    let mut previous: Option<(u64, Vec<i64>, [i64; JOINT_COUNT])> = None;
    for (k, (log_time, m)) in log.joints.iter().enumerate() {
        assert_eq!(m.tick, k as u64);
        assert_eq!(m.duty.len(), 3);
        // Sample times: the last synthesised edge since the previous tick (offset < 0, after
        // the previous read), else the read time (offset 0); strictly increasing per joint.
        let sample: [i64; JOINT_COUNT] =
            std::array::from_fn(|j| m.sample_time_nanos(*log_time, j).unwrap());
        for j in 0..JOINT_COUNT {
            let offset = m.sample_offset_nanos[j];
            assert!(offset <= 0, "tick {k} joint {j}: offset {offset}");
            if let Some((prev_time, prev_counts, prev_sample)) = &previous {
                assert!(sample[j] > prev_sample[j], "tick {k} joint {j}");
                assert!(
                    sample[j] > *prev_time as i64,
                    "tick {k} joint {j}: edge before the last read"
                );
                if m.counts[j] != prev_counts[j] {
                    assert!(
                        offset < 0,
                        "tick {k} joint {j}: counts changed, no edge time"
                    );
                }
            }
        }
        previous = Some((*log_time, m.counts.clone(), sample));
        for (j, moved) in moved.iter_mut().enumerate() {
            assert!(f64::from(m.duty[j]).abs() <= cfg.duty_limit);
            let q = m.counts[j] as f64 / cfg.joints[j].counts_per_rad();
            assert_eq!(
                m.q_rad[j], q as f32,
                "q_rad must be counts / counts_per_rad"
            );
            *moved |= m.counts[j] != 0;
        }
    }
    assert_eq!(
        moved, [true; 3],
        "every joint should move under a 0.2+ duty sine"
    );
    // Log times strictly increase by about one period.
    for w in log.joints.windows(2) {
        let dt = w[1].0 - w[0].0;
        // 2 ms ± the simulated wake-up jitter.
        assert!((1_800_000..2_300_000).contains(&dt), "dt {dt}");
    }
    assert_eq!(log.transforms.len(), 25, "/tf at the default 25 Hz for 1 s");
    let tf = &log.transforms[0].1.transforms;
    let chain: Vec<(&str, &str)> = tf
        .iter()
        .map(|t| (t.parent_frame_id.as_str(), t.child_frame_id.as_str()))
        .collect();
    assert_eq!(
        chain,
        [
            ("body", "hip"),
            ("hip", "thigh"),
            ("thigh", "knee"),
            ("knee", "foot")
        ]
    );
    assert_eq!(log.loop_diagnostics.len(), 10);
    assert!(
        log.loop_diagnostics
            .iter()
            .all(|(_, d)| d.dropped_records == 0)
    );

    // Schemas: protobuf for every tick channel, the well-known one for /tf; the URDF as the
    // ROS 2 string the viewers read.
    for ch in &log.channels {
        let want = match ch.topic.as_str() {
            TOPIC_ROBOT_DESCRIPTION => (
                ROBOT_DESCRIPTION_MESSAGE_ENCODING,
                ROBOT_DESCRIPTION_SCHEMA_ENCODING,
            ),
            _ => ("protobuf", "protobuf"),
        };
        assert_eq!(
            (ch.message_encoding.as_str(), ch.schema_encoding.as_str()),
            want,
            "{}",
            ch.topic
        );
    }
    let urdf_channel = log
        .channels
        .iter()
        .find(|c| c.topic == TOPIC_ROBOT_DESCRIPTION)
        .expect("a /robot_description channel");
    assert_eq!(urdf_channel.schema_name, ROBOT_DESCRIPTION_SCHEMA_NAME);
    assert_eq!(urdf_channel.message_count, 1);
    let tf_schema = log.channels.iter().find(|c| c.topic == TOPIC_TF).unwrap();
    assert_eq!(tf_schema.schema_name, "foxglove.FrameTransforms");

    // Metadata.
    assert_eq!(log.meta(META_RECORDER, KEY_BACKEND), Some("sim"));
    assert_eq!(
        log.meta(META_RECORDER, KEY_LOG_TIME_CLOCK),
        Some("CLOCK_MONOTONIC")
    );
    let offset: i128 = log
        .meta(META_RECORDER, KEY_REALTIME_MINUS_MONOTONIC_NANOS)
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        offset > 1_000_000_000 * 1_600_000_000,
        "realtime - monotonic offset {offset}"
    );
    assert_eq!(
        log.meta(META_RECORDER, KEY_SOFTWARE_VERSION),
        Some(env!("CARGO_PKG_VERSION"))
    );
    assert_eq!(
        log.meta_f64(META_CALIBRATION, &joint_key(0, JF_COUNTS_PER_OUTPUT_REV)),
        Some(3200.0)
    );
    let nominal_m2 = log.meta_f64(META_ROBOT, KEY_LEG_M2_KG).unwrap();
    let true_m2 = log.meta_f64(META_SIM_TRUTH, KEY_LEG_M2_KG).unwrap();
    let rel = (true_m2 / nominal_m2 - 1.0).abs();
    assert!((0.02..=0.05).contains(&rel), "mass error {rel}");
    let true_coulomb = log
        .meta_f64(META_SIM_TRUTH, &joint_key(1, JF_COULOMB_NM))
        .unwrap();
    assert_eq!(
        log.meta_f64(META_ROBOT, &joint_key(1, JF_COULOMB_NM)),
        Some(0.0)
    );
    assert!(true_coulomb > 0.0);
    assert_eq!(log.meta(META_RUN_END, KEY_EXIT_REASON), Some("completed"));
    assert_eq!(log.meta(META_RUN_END, KEY_TICKS), Some("500"));
    let attached = String::from_utf8(log.attachments[ATTACHMENT_CONFIG].clone()).unwrap();
    assert_eq!(Config::from_toml_str(&attached).unwrap(), cfg);

    // Normal end: the last write to every motor pin is zero.
    assert_some_duty_was_nonzero(&pins);
    assert_motors_off(&pins);
}

#[test]
fn seeded_sim_runs_repeat_and_seeds_differ() {
    let dir = temp_dir("seed");
    let run = |name: &str, seed: &str| {
        let out = dir.join(name);
        run_ok(
            sim_fast()
                .args(["--profile", "chirp", "--amplitude", "0.5"])
                .args([
                    "--duration",
                    "0.5",
                    "--sim-noise-counts",
                    "0.5",
                    "--seed",
                    seed,
                ])
                .arg("--out")
                .arg(&out),
        );
        Log::open(&out)
    };
    let (a, b, c) = (run("a.mcap", "7"), run("b.mcap", "7"), run("c.mcap", "8"));
    let key = |l: &Log| -> Vec<(Vec<i64>, Vec<f32>, i64)> {
        l.joints
            .iter()
            .map(|(_, m)| (m.counts.clone(), m.duty.clone(), m.lateness_micros))
            .collect()
    };
    assert_eq!(key(&a), key(&b));
    assert_eq!(a.metadata[META_SIM_TRUTH], b.metadata[META_SIM_TRUTH]);
    assert_ne!(a.metadata[META_SIM_TRUTH], c.metadata[META_SIM_TRUTH]);
    assert_ne!(key(&a), key(&c));
}

#[test]
fn dry_run_keeps_outputs_off_but_logs_encoders() {
    let dir = temp_dir("dry");
    let out = dir.join("run.mcap");
    let pins = dir.join("pins.log");
    run_ok(
        sim_fast()
            .args(["--profile", "square", "--amplitude", "0.5"])
            .args(["--duration", "0.4", "--dry-run"])
            .arg("--out")
            .arg(&out)
            .arg("--sim-pin-log")
            .arg(&pins),
    );
    let log = Log::open(&out);
    assert_eq!(log.joints.len(), 200);
    assert!(log.joints.iter().all(|(_, m)| m.duty == vec![0.0; 3]));
    assert_eq!(log.meta(META_RECORDER, KEY_DRY_RUN), Some("true"));
    // No pin was ever driven non-zero.
    let text = std::fs::read_to_string(&pins).unwrap();
    assert!(text.lines().all(|l| l.ends_with(" 0")), "{text}");
}

#[test]
fn max_duty_can_only_lower_the_limit() {
    let dir = temp_dir("maxduty");
    let run = |max: &str| {
        let out = dir.join(format!("{max}.mcap"));
        run_ok(
            sim_fast()
                .args(["--profile", "square", "--amplitude", "1"])
                .args(["--duration", "0.2", "--max-duty", max])
                .arg("--out")
                .arg(&out),
        );
        Log::open(&out)
    };
    let high = run("0.9");
    assert_eq!(high.meta_f64(META_RECORDER, KEY_DUTY_LIMIT), Some(0.6));
    assert!(
        high.joints
            .iter()
            .all(|(_, m)| m.duty.iter().all(|d| d.abs() <= 0.6))
    );
    let low = run("0.2");
    assert_eq!(low.meta_f64(META_RECORDER, KEY_DUTY_LIMIT), Some(0.2));
    assert!(low.joints.iter().any(|(_, m)| m.duty[0].abs() > 0.19));
    assert!(
        low.joints
            .iter()
            .all(|(_, m)| m.duty.iter().all(|d| d.abs() <= 0.2))
    );
    let bad = recorder()
        .args(["--backend", "sim", "--max-duty", "1.5", "--duration", "0.1"])
        .arg("--out")
        .arg(dir.join("x.mcap"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--max-duty"));
}

#[test]
fn hold_reaches_the_target_angles() {
    let dir = temp_dir("hold");
    let out = dir.join("run.mcap");
    // On the default sim leg, whose friction only slides: the hold's PID is not tuned to break a
    // sticking joint loose near its target (with `--sim-friction stiction` hip_roll stops 0.1 rad
    // short of 0.2 rad and stays there).
    run_ok(
        sim_fast()
            .args(["--hold", "0.2,0.5,-0.4", "--duration", "4"])
            .arg("--out")
            .arg(&out),
    );
    let log = Log::open(&out);
    let last = &log.joints.last().unwrap().1;
    for (j, target) in [0.2, 0.5, -0.4].into_iter().enumerate() {
        assert!(
            (f64::from(last.q_rad[j]) - target).abs() < 0.05,
            "joint {j}: {} vs {target}",
            last.q_rad[j]
        );
    }
}

#[test]
fn rate_option_changes_the_tick_period() {
    let dir = temp_dir("rate");
    let out = dir.join("run.mcap");
    run_ok(
        sim_fast()
            .args([
                "--rate",
                "1000",
                "--duration",
                "0.5",
                "--sim-jitter-us",
                "0",
            ])
            .arg("--out")
            .arg(&out),
    );
    let log = Log::open(&out);
    assert_eq!(log.joints.len(), 500);
    assert_eq!(log.joints[1].0 - log.joints[0].0, 1_000_000);
    let bad = recorder()
        .args(["--backend", "sim", "--rate", "2000"])
        .arg("--out")
        .arg(dir.join("x.mcap"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("loop_rate_hz"));
}

#[test]
fn csv_profile_is_followed() {
    let dir = temp_dir("csv");
    let csv = dir.join("p.csv");
    std::fs::write(
        &csv,
        "time_secs,d0,d1,d2\n0,0.1,0,0\n0.1,0,-0.25,0\n0.2,0,0,0\n",
    )
    .unwrap();
    let out = dir.join("run.mcap");
    run_ok(
        sim_fast()
            .args(["--sim-jitter-us", "0", "--duration", "0.3", "--profile"])
            .arg(format!("csv:{}", csv.display()))
            // No soft start: the rows as written (the ramp has its own test).
            .args(config_args(&dir, "no-ramp.toml", |c| {
                c.protection.ramp_secs = 0.0
            }))
            .arg("--out")
            .arg(&out),
    );
    let log = Log::open(&out);
    let q = recorder::quantise_duty;
    // `as f32` is exact for a quantised duty (a multiple of 2^-16 in [-1, 1]).
    assert_eq!(log.joints[10].1.duty, vec![q(0.1) as f32, 0.0, 0.0]);
    assert_eq!(f64::from(q(0.1) as f32), q(0.1));
    assert!((q(0.1) - 0.1).abs() <= recorder::DUTY_STEP);
    assert_eq!(log.joints[60].1.duty, vec![0.0, -0.25, 0.0]);
    assert_eq!(log.joints[120].1.duty, vec![0.0, 0.0, 0.0]);
}
