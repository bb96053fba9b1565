//! Errors from a hardware backend (GPIO, PWM, encoder event stream).

#[derive(Debug, thiserror::Error)]
pub enum HardwareError {
    #[error("GPIO pin {pin}: {message}")]
    Pin { pin: u8, message: String },
    #[error("PWM on pin {pin}: {message}")]
    Pwm { pin: u8, message: String },
    #[error("joint index {joint} out of range (0..{count})")]
    NoSuchJoint { joint: usize, count: usize },
    #[error("backend {backend:?} is not available: {reason}")]
    Unavailable {
        backend: &'static str,
        reason: String,
    },
    #[error("encoder thread stopped: {0}")]
    EncoderThread(String),
    /// The simulated leg's external plant (`--sim-plant`) failed.
    #[error(transparent)]
    PlantProcess(#[from] crate::sim::PlantProcessError),
}
