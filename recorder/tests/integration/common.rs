//! Helpers for the process-level tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The recorder binary; under `RECORDER_TEST_RUNNER` (e.g. "qemu-aarch64 -L
/// /usr/aarch64-linux-gnu", set by scripts/cross-pi.sh) it runs through that.
pub fn recorder() -> Command {
    let bin = env!("CARGO_BIN_EXE_recorder");
    match std::env::var("RECORDER_TEST_RUNNER") {
        Ok(runner) if !runner.trim().is_empty() => {
            let mut words = runner.split_whitespace();
            let mut cmd = Command::new(words.next().unwrap());
            cmd.args(words).arg(bin);
            cmd
        }
        _ => Command::new(bin),
    }
}

/// The recorder on the simulated leg, on the virtual clock (`--sim-fast`): as fast as it
/// computes, and repeatable.
pub fn sim_fast() -> Command {
    let mut cmd = recorder();
    cmd.args(["--backend", "sim", "--sim-fast"]);
    cmd
}

/// A fresh directory per test.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("recorder-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn run_ok(cmd: &mut Command) -> Output {
    let out = cmd.output().expect("run recorder");
    assert!(
        out.status.success(),
        "recorder failed: {}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Final EN duty and IN levels per motor pin from a sim pin log
/// (`duty PIN D` / `level PIN 0|1` lines).
pub fn last_pin_values(log: &Path) -> std::collections::BTreeMap<u8, f64> {
    let text = std::fs::read_to_string(log).expect("pin log");
    let mut last = std::collections::BTreeMap::new();
    for line in text.lines() {
        let parts: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(parts.len(), 3, "bad pin log line {line:?}");
        last.insert(parts[1].parse().unwrap(), parts[2].parse().unwrap());
    }
    last
}

/// Every motor pin of the default map (EN 12/13/18, IN 22/23/24/25/20/21)
/// was last written 0: duty 0 and direction low.
pub fn assert_motors_off(log: &Path) {
    let last = last_pin_values(log);
    for pin in [12u8, 13, 18, 22, 23, 24, 25, 20, 21] {
        assert_eq!(last.get(&pin), Some(&0.0), "pin {pin} last write: {last:?}");
    }
}

/// Last non-zero activity existed (the motors really ran before the exit).
pub fn assert_some_duty_was_nonzero(log: &Path) {
    let text = std::fs::read_to_string(log).unwrap();
    assert!(
        text.lines()
            .any(|l| l.starts_with("duty") && !l.ends_with(" 0")),
        "the motors never ran: the test would prove nothing"
    );
}

/// True when the tests run the binary through qemu-user (scripts/cross-pi.sh).
pub fn under_emulation() -> bool {
    std::env::var("RECORDER_TEST_RUNNER").is_ok_and(|r| !r.trim().is_empty())
}

/// Watchdog timeout the real-time tests run with: 0.5 s (1 s under qemu,
/// whose code translation stalls start-up by tens of ms). The 0.1 s default
/// is for a Pi with nothing else to do; a loaded 2-core CI machine showed
/// 90 ms wake-up delays, and a flaky trip would prove nothing.
pub fn test_watchdog_secs() -> f64 {
    if under_emulation() { 1.0 } else { 0.5 }
}

/// Extra arguments for real-time runs: a config with [`test_watchdog_secs`].
pub fn realtime_args(dir: &Path) -> Vec<std::ffi::OsString> {
    config_args(dir, "test.toml", |_| {})
}

/// `--config FILE` with the default config changed by `edit` (and the real-time tests'
/// watchdog, [`test_watchdog_secs`]), written to `dir/name`.
pub fn config_args(
    dir: &Path,
    name: &str,
    edit: impl FnOnce(&mut recorder::Config),
) -> Vec<std::ffi::OsString> {
    let mut cfg = recorder::Config {
        watchdog_timeout_secs: test_watchdog_secs(),
        ..recorder::Config::default()
    };
    edit(&mut cfg);
    let path = dir.join(name);
    std::fs::write(&path, cfg.to_toml_string()).unwrap();
    vec!["--config".into(), path.into_os_string()]
}

/// Calls `poll` every 10 ms until it gives a value, for up to `limit`; `None` if it never did.
pub fn poll_until<T>(limit: std::time::Duration, mut poll: impl FnMut() -> Option<T>) -> Option<T> {
    let start = std::time::Instant::now();
    loop {
        if let Some(value) = poll() {
            return Some(value);
        }
        if start.elapsed() > limit {
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// Polls the sim pin log until every motor pin's last write is 0 (after `since`), up to
/// `limit`; the time it took, or `None`.
pub fn time_until_motors_off(
    log: &Path,
    since: std::time::Instant,
    limit: std::time::Duration,
) -> Option<std::time::Duration> {
    loop {
        if let Ok(text) = std::fs::read_to_string(log) {
            let mut last = std::collections::BTreeMap::new();
            // A line may be half-written at the end: only whole lines count.
            for line in text.lines().filter(|l| l.split_whitespace().count() == 3) {
                let parts: Vec<&str> = line.split_whitespace().collect();
                if let (Ok(pin), Ok(v)) = (parts[1].parse::<u8>(), parts[2].parse::<f64>()) {
                    last.insert(pin, v);
                }
            }
            if [12u8, 13, 18, 22, 23, 24, 25, 20, 21]
                .iter()
                .all(|p| last.get(p) == Some(&0.0))
            {
                return Some(since.elapsed());
            }
        }
        if since.elapsed() > limit {
            return None;
        }
        std::thread::sleep(std::time::Duration::from_micros(500));
    }
}

/// The state letter of a process (`/proc/PID/stat`: R, S, T for stopped, …).
pub fn process_state(pid: u32) -> Option<char> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name is in parentheses and may hold spaces: the state follows the last ')'.
    stat.rsplit_once(')')?.1.trim_start().chars().next()
}

/// A recording as the tests look at it: every tick as its whole message, through the format's
/// one reader (`minibot_log::Recording`), which also checks every tick on the way in.
pub struct Log {
    pub joints: Vec<(u64, minibot_log::LegJoints)>,
    pub loop_diagnostics: Vec<(u64, minibot_log::LoopDiagnostics)>,
    pub transforms: Vec<(u64, minibot_log::FrameTransforms)>,
    pub metadata: std::collections::BTreeMap<String, std::collections::BTreeMap<String, String>>,
    pub attachments: std::collections::BTreeMap<String, Vec<u8>>,
    pub channels: Vec<minibot_log::ChannelInfo>,
    /// No footer: cut off.
    pub truncated: bool,
    /// What the reader could not read (none in a file the recorder finished).
    pub loss: minibot_log::DataLoss,
}

impl Log {
    pub fn open(path: impl AsRef<Path>) -> Log {
        let rec = minibot_log::Recording::open(path.as_ref())
            .unwrap_or_else(|e| panic!("{}: {e}", path.as_ref().display()));
        Log::from(rec)
    }

    pub fn from_bytes(bytes: &[u8]) -> Log {
        Log::from(minibot_log::Recording::from_bytes(Path::new("test.mcap"), bytes).unwrap())
    }

    pub fn meta(&self, record: &str, key: &str) -> Option<&str> {
        self.metadata.get(record)?.get(key).map(String::as_str)
    }

    pub fn meta_f64(&self, record: &str, key: &str) -> Option<f64> {
        self.meta(record, key)?.parse().ok()
    }
}

impl From<minibot_log::Recording> for Log {
    fn from(rec: minibot_log::Recording) -> Log {
        Log {
            joints: rec.joint_messages(),
            truncated: !rec.has_footer,
            attachments: rec
                .attachments
                .iter()
                .map(|a| (a.name.clone(), a.data.clone()))
                .collect(),
            loop_diagnostics: rec.loop_diagnostics,
            transforms: rec.transforms,
            metadata: rec.metadata,
            channels: rec.channels,
            loss: rec.loss,
        }
    }
}

/// Runs a 1 s sim recording with the config `text` (written to `dir`), which must be refused:
/// asserts the exit failed and that neither a pin nor the file was touched, and returns stderr.
pub fn refused_before_any_pin(dir: &Path, text: &str) -> String {
    let cfg = dir.join("refused.toml");
    std::fs::write(&cfg, text).unwrap();
    let pins = dir.join("pins.log");
    let out = recorder()
        .args(["--backend", "sim", "--duration", "1"])
        .arg("--config")
        .arg(&cfg)
        .arg("--out")
        .arg(dir.join("run.mcap"))
        .arg("--sim-pin-log")
        .arg(&pins)
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(!pins.exists(), "a pin was touched");
    assert!(!dir.join("run.mcap").exists());
    String::from_utf8_lossy(&out.stderr).into_owned()
}
