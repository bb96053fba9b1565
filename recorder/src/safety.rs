//! Motors never left running. [`SafeMotors`] is the only way the program
//! writes motor outputs; once it is stopped (any exit path) it stays off.
//! It is shared by the loop, the watchdog, the panic hook and `main`, each of
//! which may stop it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use crate::{HardwareError, MotorOutput};

/// Shared, latching motor output.
#[derive(Clone)]
pub struct SafeMotors {
    inner: Arc<Mutex<Box<dyn MotorOutput>>>,
    stopped: Arc<AtomicBool>,
}

impl SafeMotors {
    pub fn new(output: Box<dyn MotorOutput>) -> SafeMotors {
        SafeMotors {
            inner: Arc::new(Mutex::new(output)),
            stopped: Arc::new(AtomicBool::new(false)),
        }
    }

    fn lock(&self) -> MutexGuard<'_, Box<dyn MotorOutput>> {
        // A panic while holding the lock must not stop us from switching off.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Writes one joint's duty, unless the motors were stopped.
    pub fn set_duty(&self, joint: usize, duty: f64) -> Result<(), HardwareError> {
        let mut out = self.lock();
        // Checked under the lock: a stop that raced us is not overwritten.
        if self.stopped.load(Ordering::SeqCst) {
            return Ok(());
        }
        out.set_duty(joint, duty)
    }

    /// Duty 0 and direction pins low on every joint, and latches off.
    pub fn stop(&self) -> Result<(), HardwareError> {
        self.stopped.store(true, Ordering::SeqCst);
        self.lock().all_off()
    }

    /// As [`stop`](Self::stop) but never blocks (for the panic hook: the
    /// panicking thread may hold the lock; its guard stops on unwind).
    pub fn try_stop(&self) -> bool {
        self.stopped.store(true, Ordering::SeqCst);
        match self.inner.try_lock() {
            Ok(mut out) => out.all_off().is_ok(),
            Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner().all_off().is_ok(),
            Err(std::sync::TryLockError::WouldBlock) => false,
        }
    }

    pub fn is_stopped(&self) -> bool {
        self.stopped.load(Ordering::SeqCst)
    }
}

/// Stops the motors when dropped, including while unwinding from a panic.
pub struct MotorsOffGuard(pub SafeMotors);

impl Drop for MotorsOffGuard {
    fn drop(&mut self) {
        let _ = self.0.stop();
    }
}

/// Installs a panic hook that stops the motors before the default report,
/// so a panic on ANY thread (writer, encoder, watchdog) switches them off.
pub fn install_panic_stop(motors: SafeMotors) {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        motors.try_stop();
        previous(info);
    }));
}

/// Text of a panic payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "non-string panic payload".to_string()
    }
}
