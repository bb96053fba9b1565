//! Why the loop should stop: set asynchronously by signal handlers, the
//! watchdog and other threads; polled by the loop once per tick.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// The first reason to stop wins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum StopReason {
    Sigint = 1,
    Sigterm = 2,
    Watchdog = 3,
    ThreadPanic = 4,
}

impl StopReason {
    pub fn as_str(self) -> &'static str {
        match self {
            StopReason::Sigint => "SIGINT",
            StopReason::Sigterm => "SIGTERM",
            StopReason::Watchdog => "watchdog",
            StopReason::ThreadPanic => "thread panic",
        }
    }
}

/// Shared stop request.
#[derive(Clone, Default)]
pub struct StopFlags {
    reason: Arc<AtomicU8>,
    sigint: Arc<AtomicBool>,
    sigterm: Arc<AtomicBool>,
}

impl StopFlags {
    pub fn new() -> StopFlags {
        StopFlags::default()
    }

    /// Routes SIGINT and SIGTERM to this flag set (async-signal-safe: the
    /// handler only stores an atomic).
    pub fn register_signals(&self) -> std::io::Result<()> {
        signal_hook::flag::register(signal_hook::consts::SIGINT, self.sigint.clone())?;
        signal_hook::flag::register(signal_hook::consts::SIGTERM, self.sigterm.clone())?;
        Ok(())
    }

    pub fn request(&self, reason: StopReason) {
        let _ = self
            .reason
            .compare_exchange(0, reason as u8, Ordering::SeqCst, Ordering::SeqCst);
    }

    /// The stop reason, if any (signals are folded in here).
    pub fn reason(&self) -> Option<StopReason> {
        if self.sigint.load(Ordering::SeqCst) {
            self.request(StopReason::Sigint);
        }
        if self.sigterm.load(Ordering::SeqCst) {
            self.request(StopReason::Sigterm);
        }
        match self.reason.load(Ordering::SeqCst) {
            1 => Some(StopReason::Sigint),
            2 => Some(StopReason::Sigterm),
            3 => Some(StopReason::Watchdog),
            4 => Some(StopReason::ThreadPanic),
            _ => None,
        }
    }
}
