//! The steps of a recording that do I/O, in order: the robot's lock → backend (pins created low)
//! → motors guarded → panic hook and signals → live view → loop thread (waiting; real-time set on
//! it) → file → watchdog, and the loop starts → motors off → file finished. Every way
//! out of here switches the motors off: the guard on return or unwind, the panic hook for other
//! threads, the watchdog for stalls.

use std::io::IsTerminal;
use std::os::unix::thread::JoinHandleExt;
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use minibot_log::RunEndRecord;

use super::error::RunError;
use super::header::{file_header, wall_clock};
use super::plan::RunPlan;
use crate::live::{LiveOptions, LiveView};
use crate::realtime::RealtimeRefused;
use crate::run_lock::RunLock;
use crate::status_line::StatusLine;
use crate::{
    Config, ExitReason, HardwareError, Heartbeat, LogHandle, LoopIo, LoopOutcome, MotorsOffGuard,
    SafeMotors, Status, StopFlags, StopReason, Watchdog, WriterOptions,
};

/// What a finished recording reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub outcome: LoopOutcome,
    pub bytes_on_disk: u64,
    /// The file written, or the first … last part and their count.
    pub written: String,
    /// Records the viewers missed (the file has them).
    pub live_dropped: u64,
}

/// Runs the recording `plan` decides. `say` gets the lines a user needs while the run goes on
/// (what `auto` chose, real-time, where the live view listens).
pub fn record(plan: RunPlan, say: &mut dyn FnMut(&str)) -> Result<RunReport, RunError> {
    let config = &plan.config;
    let pin_log = match &plan.sim.pin_log {
        Some(p) => Some(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(|source| RunError::PinLog {
                    path: p.display().to_string(),
                    source,
                })?,
        ),
        None => None,
    };

    // 0. One recorder per robot: the lock before any pin, held until this function returns.
    let _lock = match &plan.lock {
        Some(path) => Some(RunLock::acquire(path).map_err(RunError::Lock)?),
        None => None,
    };

    // 1. Hardware: pins are created low.
    let backend = crate::open_backend(
        plan.backend,
        config,
        config.nominal_leg(),
        plan.sim.setup(pin_log),
    )
    .map_err(RunError::Backend)?;
    if let Some(note) = plan.backend_note {
        say(note);
    }
    if backend.sim.is_none() {
        let given = [
            (plan.sim.initial_q_given, "--sim-initial-q"),
            (plan.sim.plant_command.is_some(), "--sim-plant"),
        ];
        if let Some((_, option)) = given.into_iter().find(|(given, _)| *given) {
            return Err(RunError::SimOnly {
                option,
                backend: backend.name,
            });
        }
    }
    let header = file_header(&plan, &backend, wall_clock(&plan));
    let motors = SafeMotors::new(backend.motors, backend.off_switch);
    let _guard = MotorsOffGuard(motors.clone());
    let stop = StopFlags::new();
    crate::install_panic_stop(motors.clone(), stop.clone());
    stop.register_signals().map_err(RunError::Signals)?;

    // 2. Viewers, before the file: a port in use is an error before anything was written.
    let live = start_live(&plan, say)?;

    // 3. The loop's thread, waiting for its log: real-time is set on it (and may be refused)
    //    before the file exists.
    let heartbeat = Heartbeat::default();
    let show_status = !plan.quiet && std::io::stderr().is_terminal();
    let (status, status_line) = if show_status {
        let (tx, line) = StatusLine::spawn().map_err(RunError::Thread)?;
        (Some(tx), Some(line))
    } else {
        (None, None)
    };
    // First encoder faults per joint: printed by their own thread, never by the loop.
    let (encoder_alerts, _alert_printer) =
        crate::encoder::spawn_alert_printer(crate::joint_names(config))
            .map_err(RunError::Thread)?;
    let (go_tx, go_rx) = std::sync::mpsc::channel::<Option<Arc<LogHandle>>>();
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    // Not a scoped thread: a loop wedged in a hardware call must not keep the process alive
    // once the watchdog has switched the motors off (see `wait_for_loop`).
    let loop_thread = {
        let (motors, stop, heartbeat) = (motors.clone(), stop.clone(), heartbeat.clone());
        let mut encoders = backend.encoders;
        let mut clock = backend.clock;
        let (settings, profile, hold) = (
            plan.loop_settings.clone(),
            plan.profile.clone(),
            plan.hold.clone(),
        );
        std::thread::Builder::new()
            .name("control-loop".into())
            .spawn(move || {
                let Ok(Some(log)) = go_rx.recv() else {
                    return;
                };
                let mut offer_status = |s: &Status| {
                    if let Some(tx) = &status {
                        tx.offer(s);
                    }
                };
                let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    crate::run_loop(
                        &settings,
                        &profile,
                        hold,
                        LoopIo {
                            motors: &motors,
                            encoders: &mut *encoders,
                            clock: &mut *clock,
                            log: &log,
                            stop: &stop,
                            heartbeat: &heartbeat,
                            status: Some(&mut offer_status),
                            encoder_alerts: Some(&encoder_alerts),
                        },
                    )
                }));
                // Our handle on the writer goes before the result, so `record` can finish the file.
                drop(log);
                let _ = done_tx.send(result);
            })
            .map_err(RunError::Thread)?
    };
    if let Some(request) = &plan.realtime {
        let outcome = crate::realtime::apply(loop_thread.as_pthread_t(), request);
        if request.required && !outcome.refused.is_empty() {
            let _ = go_tx.send(None);
            return Err(RunError::Realtime(RealtimeRefused(
                outcome.refused.join("; "),
            )));
        }
        if let Some(line) = outcome.line() {
            say(&line);
        }
    }

    // 4. The file: metadata and config first, then the writer thread.
    let writer_options = WriterOptions {
        tap: live
            .as_ref()
            .map(|v| Box::new(v.feed()) as Box<dyn crate::RecordTap>),
        waiting_heartbeat: Some(heartbeat.clone()),
        ..plan.writer_options()
    };
    let log = LogHandle::create(&plan.output.out, writer_options, header).map_err(|source| {
        let _ = go_tx.send(None);
        RunError::Create {
            path: plan.output.first_file.display().to_string(),
            source,
        }
    })?;

    // 5. The watchdog, then the loop.
    let watchdog = Watchdog::spawn(
        heartbeat.clone(),
        plan.watchdog_timeout,
        motors.clone(),
        stop.clone(),
    );
    let log = Arc::new(log);
    let _ = go_tx.send(Some(log.clone()));
    let Some(loop_result) = wait_for_loop(&done_rx, &watchdog, plan.stuck_grace) else {
        // The watchdog has stopped the motors (it sets `tripped` after its stop returned). The
        // writer kept flushing meanwhile, so the file holds every tick up to the stall; it
        // cannot be finished while the wedged thread holds the writer's handle.
        drop(watchdog);
        return Err(RunError::LoopStuck {
            timeout_secs: plan.watchdog_timeout.as_secs_f64(),
            path: plan.output.out.display().to_string(),
        });
    };
    let Ok(log) = Arc::try_unwrap(log) else {
        return Err(RunError::LogStillHeld);
    };
    // 6. Motors off before anything else can go wrong.
    let off = motors.stop();
    drop(watchdog);
    if let Some(line) = status_line {
        line.finish();
    }
    let outcome = match loop_result {
        Ok(Ok(outcome)) => outcome,
        Ok(Err(hw)) => {
            let _ = log.finish(run_end("hardware error", None, config));
            return Err(RunError::Hardware(hw));
        }
        Err(panic) => {
            stop.request(StopReason::ThreadPanic);
            let _ = log.finish(run_end("control loop panicked", None, config));
            return Err(RunError::LoopPanicked(crate::panic_message(&*panic)));
        }
    };
    off.map_err(RunError::MotorsOff)?;
    let report = log
        .finish(run_end(&outcome.exit.describe(), Some(&outcome), config))
        .map_err(|source| RunError::Write {
            what: match plan.output.split_interval {
                Some(_) => format!("the parts of {}", plan.output.out.display()),
                None => plan.output.out.display().to_string(),
            },
            source,
        });
    let live_dropped = live.map_or(0, |view| {
        let dropped = view.dropped();
        view.finish();
        dropped
    });
    match &outcome.exit {
        ExitReason::Stopped(StopReason::Watchdog) => {
            report?;
            Err(RunError::Watchdog {
                timeout_secs: plan.watchdog_timeout.as_secs_f64(),
            })
        }
        ExitReason::Stopped(StopReason::ThreadPanic) => {
            report?;
            Err(RunError::ThreadPanic {
                what: crate::first_panic()
                    .unwrap_or("a thread panicked")
                    .to_string(),
            })
        }
        ExitReason::WriterFailed => {
            report?;
            Err(RunError::WriterStopped)
        }
        ExitReason::Stalled(stall) => {
            report?;
            let p = &config.protection;
            Err(RunError::Stall {
                joint: config.joints[stall.joint].name.clone(),
                duty: stall.duty,
                secs: stall.secs,
                travel_rad: stall.travel_rad,
                stall_duty: p.stall_duty,
                stall_speed_rad_s: p.stall_speed_rad_s,
            })
        }
        ExitReason::Completed | ExitReason::Stopped(_) => {
            let report = report?;
            let written = match plan.output.split_interval {
                None => plan.output.out.display().to_string(),
                Some(_) => format!(
                    "{} … {} ({} parts)",
                    plan.output.first_file.display(),
                    report.last_path.display(),
                    report.parts
                ),
            };
            Ok(RunReport {
                outcome,
                bytes_on_disk: report.bytes_on_disk,
                written,
                live_dropped,
            })
        }
    }
}

fn start_live(plan: &RunPlan, say: &mut dyn FnMut(&str)) -> Result<Option<LiveView>, RunError> {
    if !plan.live() {
        return Ok(None);
    }
    let config = &plan.config;
    let view = LiveView::start(&LiveOptions {
        foxglove_bind: plan.output.foxglove_bind,
        rerun_url: plan.output.rerun_url.clone(),
        tf_every_n_ticks: plan.output.tf_every_n_ticks,
        leg: config.nominal_leg(),
        joint_names: crate::joint_names(config),
        realtime_minus_monotonic_nanos: wall_clock(plan).0,
    })
    .map_err(RunError::Live)?;
    if let Some(addr) = view.foxglove_addr {
        say(&format!("live: Foxglove WebSocket on ws://{addr}"));
    }
    if let Some(url) = &plan.output.rerun_url {
        say(&format!("live: streaming to Rerun at {url}"));
    }
    Ok(Some(view))
}

fn run_end(reason: &str, outcome: Option<&LoopOutcome>, config: &Config) -> RunEndRecord {
    RunEndRecord {
        exit_reason: reason.to_string(),
        ticks: outcome.map(|o| o.ticks),
        dropped_records: outcome.map(|o| o.dropped_records),
        worst_lateness_nanos: outcome.map(|o| o.worst_lateness_nanos),
        overruns: outcome.map(|o| o.overruns),
        soft_limit_ticks: outcome.map(|o| o.protection.soft_limit_ticks),
        current_limit_ticks: outcome.map(|o| o.protection.current_limit_ticks),
        stalled_joint: outcome.and_then(|o| match &o.exit {
            ExitReason::Stalled(s) => Some(config.joints[s.joint].name.clone()),
            _ => None,
        }),
        ..RunEndRecord::default()
    }
}

/// What the control-loop thread hands back: its result, or the payload of its panic.
type LoopResult = std::thread::Result<Result<LoopOutcome, HardwareError>>;

/// Waits for the control loop to end. `None` when the watchdog tripped and the loop still had
/// not returned `grace` later: it is wedged in a call that does not come back.
fn wait_for_loop(
    done: &Receiver<LoopResult>,
    watchdog: &Watchdog,
    grace: Duration,
) -> Option<LoopResult> {
    let mut tripped_at: Option<Instant> = None;
    loop {
        match done.recv_timeout(Duration::from_millis(20)) {
            Ok(result) => return Some(result),
            // The thread always sends (its panics are caught), so this is unreachable in practice.
            Err(RecvTimeoutError::Disconnected) => {
                return Some(Err(Box::new("the control loop thread vanished")));
            }
            Err(RecvTimeoutError::Timeout) => {
                if watchdog.tripped()
                    && tripped_at.get_or_insert_with(Instant::now).elapsed() > grace
                {
                    return None;
                }
            }
        }
    }
}
