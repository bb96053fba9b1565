//! The protection between the profile and the bridges, through the binary on the simulated leg,
//! whose joints have hard stops at the leg's mechanical range (±2.3, ±2.3, ±2.6 rad): soft limits
//! keep a step off them, a joint driven into a stop stalls the run, the current guard holds the
//! bridge's 2 A, the soft start ramps, and an open-ended driving profile needs a run length.

use crate::common::Log;
use crate::common::*;

use minibot_log::*;
use recorder::{Config, LEG_RANGE_RAD, default_soft_limits_rad};

/// A `--sim-fast` run of `secs` with `args` and a config changed by `edit`.
fn run(
    name: &str,
    secs: &str,
    args: &[&str],
    edit: impl FnOnce(&mut Config),
) -> (std::process::Output, std::path::PathBuf) {
    let dir = temp_dir(name);
    let out = sim_fast()
        .args(["--duration", secs])
        .args(args)
        .args(config_args(&dir, "leg.toml", edit))
        .arg("--out")
        .arg(dir.join("run.mcap"))
        .arg("--sim-pin-log")
        .arg(dir.join("pins.log"))
        .output()
        .unwrap();
    (out, dir)
}

fn joint_range(log: &Log, j: usize) -> (f64, f64) {
    log.joints
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (_, m)| {
            let q = f64::from(m.q_rad[j]);
            (lo.min(q), hi.max(q))
        })
}

#[test]
fn a_step_into_each_soft_limit_stays_within_five_centiradians_of_it() {
    for j in 0..3 {
        for sign in [1.0, -1.0] {
            let mut amplitude = [0.0; 3];
            amplitude[j] = 0.6 * sign;
            let amplitude = format!(
                "--amplitude={},{},{}",
                amplitude[0], amplitude[1], amplitude[2]
            );
            let name = format!("soft-limit-{j}-{sign}");
            // The hip roll lifts the whole leg sideways: at +0.6 duty gravity holds it at
            // +0.32 rad (and the run would stop as a stall), so its upper limit here is 0.25.
            let (lo, hi) = if j == 0 {
                (default_soft_limits_rad(0).0, 0.25)
            } else {
                default_soft_limits_rad(j)
            };
            let (out, dir) = run(
                &name,
                "4",
                &["--profile", "step", "--step-time", "0.1", &amplitude],
                |c| {
                    c.joints[j].min_q_rad = Some(lo);
                    c.joints[j].max_q_rad = Some(hi);
                },
            );
            assert!(
                out.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            let log = Log::open(dir.join("run.mcap"));
            let (q_min, q_max) = joint_range(&log, j);
            let (overshoot, reached) = if sign > 0.0 {
                (q_max - hi, q_max)
            } else {
                (lo - q_min, q_min)
            };
            let limit = if sign > 0.0 { hi } else { lo };
            eprintln!("{name}: limit {limit} reached {reached:.4}, overshoot {overshoot:+.4} rad");
            assert!(
                overshoot < 0.05,
                "{name}: {overshoot} rad past the soft limit {limit}"
            );
            // The step did drive the joint to its limit (else the check is empty) and never to
            // the hard stop.
            assert!(
                (reached - limit).abs() < 0.1,
                "{name}: only reached {reached}"
            );
            let (stop_lo, stop_hi) = LEG_RANGE_RAD[j];
            assert!(
                q_max < stop_hi && q_min > stop_lo,
                "{name}: touched a hard stop"
            );
            let flagged = log
                .joints
                .iter()
                .filter(|(_, m)| m.limit_flags & (LIMIT_FLAG_SOFT_LIMIT << j) != 0)
                .count() as u64;
            assert!(flagged > 0, "{name}: the limit never acted");
            let key = joint_key(j, JF_SOFT_LIMIT_TICKS);
            assert_eq!(
                log.meta(META_RUN_END, &key),
                Some(flagged.to_string().as_str())
            );
            assert_motors_off(&dir.join("pins.log"));
        }
    }
}

#[test]
fn a_joint_driven_into_its_hard_stop_stalls_the_run() {
    // Soft limit beyond the knee's stop (2.6 rad): nothing keeps the step off it.
    let (out, dir) = run(
        "stall",
        "10",
        &[
            "--profile",
            "step",
            "--step-time",
            "0.1",
            "--amplitude",
            "0,0,0.6",
        ],
        |c| c.joints[2].max_q_rad = Some(3.0),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("joint knee stalled") && err.contains("motors stopped"),
        "{err}"
    );
    assert_eq!(err.matches("recorder: error:").count(), 1, "{err}");
    assert_motors_off(&dir.join("pins.log"));
    let log = Log::open(dir.join("run.mcap"));
    assert!(!log.truncated);
    assert_eq!(
        log.meta(META_RUN_END, KEY_EXIT_REASON),
        Some(EXIT_REASON_STALL)
    );
    assert_eq!(log.meta(META_RUN_END, KEY_STALLED_JOINT), Some("knee"));
    // Stopped stall_secs (1 s) after the knee came to rest against its stop.
    let stop = LEG_RANGE_RAD[2].1;
    let (t_contact, _) = log
        .joints
        .iter()
        .find(|(_, m)| f64::from(m.q_rad[2]) > stop - 0.01)
        .expect("the knee reached its stop");
    let (t_last, last) = log.joints.last().unwrap();
    let detect_secs = (t_last - t_contact) as f64 * 1e-9;
    eprintln!("stall stopped the run {detect_secs:.3} s after the knee reached its stop");
    assert!((0.9..1.3).contains(&detect_secs), "{detect_secs} s");
    // Pressed into the stop by at most a few mrad: the sim's stop is stiff.
    assert!(f64::from(last.q_rad[2]) < stop + 0.005, "{}", last.q_rad[2]);
}

#[test]
fn the_hard_stop_holds_and_stays_stable_at_1_and_2_ms_ticks() {
    for rate in ["500", "1000"] {
        let (out, dir) = run(
            &format!("hard-stop-{rate}"),
            "3",
            &[
                "--rate",
                rate,
                "--profile",
                "step",
                "--step-time",
                "0.1",
                "--amplitude",
                "0,0,0.6",
            ],
            |c| {
                c.joints[2].max_q_rad = Some(3.0);
                c.protection.stall_secs = 100.0;
            },
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let log = Log::open(dir.join("run.mcap"));
        let stop = LEG_RANGE_RAD[2].1;
        let (_, q_max) = joint_range(&log, 2);
        let last = f64::from(log.joints.last().unwrap().1.q_rad[2]);
        eprintln!("{rate} Hz: knee max {q_max:.5}, at rest {last:.5} (stop {stop})");
        assert!(
            q_max < stop + 0.02,
            "{rate} Hz: {q_max} rad, bounced through"
        );
        assert!((last - stop).abs() < 0.005, "{rate} Hz: rests at {last}");
    }
}

#[test]
fn the_current_guard_holds_the_bridge_to_two_amps_at_a_standstill() {
    // Duty limit 0.99 (the most the encoder edge budget allows the default leg): a step of 0.99
    // from rest would ask 3.15 A of the L298 (12 V − 1.4 V over 2.18 + 1.15 Ω).
    let (out, dir) = run(
        "current",
        "1",
        &[
            "--profile",
            "step",
            "--step-time",
            "0.5",
            "--amplitude",
            "0,0.99,0",
        ],
        |c| c.duty_limit = 0.99,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = Log::open(dir.join("run.mcap"));
    let first = log
        .joints
        .iter()
        .find(|(_, m)| m.duty[1] != 0.0)
        .map(|(_, m)| m.clone())
        .unwrap();
    let limited = 2.0 / ((12.0 - 1.4) / (2.18 + 1.15));
    assert!(first.limit_flags & (LIMIT_FLAG_CURRENT << 1) != 0);
    assert!(
        (f64::from(first.duty[1]) - limited).abs() < 1e-3,
        "{}",
        first.duty[1]
    );
    // Once the joint moves its back-EMF lowers the current and the guard lets the duty rise.
    let most = log
        .joints
        .iter()
        .map(|(_, m)| f64::from(m.duty[1]))
        .fold(0.0, f64::max);
    assert!(most > limited + 0.2, "{most}");
    let key = joint_key(1, JF_CURRENT_LIMIT_TICKS);
    assert!(log.meta(META_RUN_END, &key).is_some_and(|n| n != "0"));
}

#[test]
fn the_soft_start_ramps_the_duty_over_ramp_secs() {
    let (out, dir) = run(
        "ramp",
        "0.3",
        &[
            "--profile",
            "step",
            "--step-time",
            "0",
            "--amplitude",
            "0.4",
            "--sim-jitter-us",
            "0",
        ],
        |c| {
            c.protection.ramp_secs = 0.2;
            // Far limits: the duty as the profile and the ramp make it.
            for j in &mut c.joints {
                j.min_q_rad = Some(-100.0);
                j.max_q_rad = Some(100.0);
            }
        },
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = Log::open(dir.join("run.mcap"));
    let t0 = log.joints[0].0;
    for (t, m) in &log.joints {
        let secs = (t - t0) as f64 * 1e-9;
        let want = 0.4 * (secs / 0.2).min(1.0);
        assert!(
            (f64::from(m.duty[2]) - want).abs() < 2e-5,
            "{secs}: {} vs {want}",
            m.duty[2]
        );
    }
}

#[test]
fn a_driving_profile_without_a_length_is_refused_and_until_stopped_allows_it() {
    let dir = temp_dir("open-ended");
    let out = recorder()
        .args(["--backend", "sim", "--profile", "sine", "--out"])
        .arg(dir.join("run.mcap"))
        .arg("--sim-pin-log")
        .arg(dir.join("pins.log"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        err.contains("--duration") && err.contains("--until-stopped"),
        "{err}"
    );
    assert!(!dir.join("pins.log").exists(), "a pin was touched");
    // `zero` drives nothing: open-ended is fine (a sensor-only recording).
    let mut zero = recorder()
        .args(["--backend", "sim", "--quiet", "--out"])
        .arg(dir.join("zero.mcap"))
        .spawn()
        .unwrap();
    // The signals are routed before the file is created (record/run.rs), so once it exists
    // SIGINT is a stop request. (A fixed 300 ms was too short under qemu on a loaded machine:
    // SIGINT's default action ended the process before the handler was in.)
    let file = dir.join("zero.mcap");
    poll_until(std::time::Duration::from_secs(30), || {
        file.exists().then_some(())
    })
    .unwrap_or_else(|| panic!("no {} 30 s after the start", file.display()));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(zero.id() as i32, libc::SIGINT) };
    assert!(zero.wait().unwrap().success());
}
