//! One recorder per robot: the lock file (`--lock`, the Pi's `lock_path`), a second recorder
//! refused naming the first one's pid, and `motors-off` asking a running recorder to stop.

use crate::common::Log;
use crate::common::*;

use std::process::Stdio;
use std::time::Duration;

use minibot_log::*;

fn spawn(dir: &std::path::Path, lock: &std::path::Path) -> std::process::Child {
    recorder()
        .args(["--backend", "sim", "--profile", "sine", "--until-stopped"])
        .args(realtime_args(dir))
        .arg("--lock")
        .arg(lock)
        .arg("--out")
        .arg(dir.join("run.mcap"))
        .arg("--sim-pin-log")
        .arg(dir.join("pins.log"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Waits until the file at `path` holds a pid (the recorder took its lock).
fn wait_for_pid(path: &std::path::Path) -> u32 {
    poll_until(Duration::from_secs(20), || {
        std::fs::read_to_string(path)
            .ok()
            .and_then(|t| t.trim().parse().ok())
    })
    .expect("no lock taken")
}

#[test]
fn a_second_recorder_is_refused_naming_the_running_ones_pid_and_touches_no_pin() {
    let dir = temp_dir("lock-second");
    let lock = dir.join("robot.lock");
    let mut first = spawn(&dir, &lock);
    let pid = wait_for_pid(&lock);
    assert_eq!(pid, first.id());
    let second_dir = dir.join("second");
    std::fs::create_dir_all(&second_dir).unwrap();
    let out = recorder()
        .args(["--backend", "sim", "--duration", "1"])
        .arg("--lock")
        .arg(&lock)
        .arg("--out")
        .arg(second_dir.join("run.mcap"))
        .arg("--sim-pin-log")
        .arg(second_dir.join("pins.log"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("another recorder (pid {pid}) is running"))
            && err.contains("robot.lock"),
        "{err}"
    );
    let pin_log = std::fs::read_to_string(second_dir.join("pins.log")).unwrap_or_default();
    assert!(
        pin_log.is_empty(),
        "the refused recorder wrote pins: {pin_log}"
    );
    assert!(!second_dir.join("run.mcap").exists());
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(first.id() as i32, libc::SIGINT) };
    assert!(first.wait().unwrap().success());
}

#[test]
fn motors_off_asks_the_running_recorder_to_stop_and_waits_for_it() {
    let dir = temp_dir("lock-motors-off");
    let lock = dir.join("robot.lock");
    let mut running = spawn(&dir, &lock);
    let pid = wait_for_pid(&lock);
    std::thread::sleep(Duration::from_millis(if under_emulation() {
        1500
    } else {
        500
    }));
    let off = recorder()
        .args(["motors-off", "--backend", "sim"])
        .arg("--lock")
        .arg(&lock)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&off.stderr);
    assert!(off.status.success(), "{err}");
    assert!(
        err.contains(&format!("the running recorder (pid {pid}) stopped")),
        "{err}"
    );
    // By the time motors-off returns, the recorder has let go of the lock: it has exited or is
    // exiting, with the file finished and the motors off.
    let status = running.wait().unwrap();
    assert!(status.success());
    assert_motors_off(&dir.join("pins.log"));
    let log = Log::open(dir.join("run.mcap"));
    assert_eq!(log.meta(META_RUN_END, KEY_EXIT_REASON), Some("SIGTERM"));
    // With nothing running, motors-off takes the free lock and says nothing of a recorder.
    let again = recorder()
        .args(["motors-off", "--backend", "sim"])
        .arg("--lock")
        .arg(&lock)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success() && !err.contains("pid"), "{err}");
}

#[test]
fn the_sim_takes_no_lock_unless_asked() {
    // Many sim recorders run side by side (the test suite): without --lock, two at once work.
    let dir = temp_dir("no-lock");
    let run = |name: &str| {
        let mut cmd = sim_fast();
        cmd.args(["--duration", "0.2", "--out"]).arg(dir.join(name));
        cmd.spawn().unwrap()
    };
    let (mut a, mut b) = (run("a.mcap"), run("b.mcap"));
    assert!(a.wait().unwrap().success());
    assert!(b.wait().unwrap().success());
}
