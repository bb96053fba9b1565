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
    PlantProcess(#[from] PlantProcessError),
}

// Here, not beside `sim::PlantProcess`: this module sits below the backends that use it.
/// What went wrong with the plant process.
#[derive(Debug, thiserror::Error)]
pub enum PlantProcessError {
    #[error("cannot start plant command `{command}`: {source}")]
    Spawn {
        command: String,
        source: std::io::Error,
    },
    #[error("plant command `{command}`: {what}: {source}")]
    Io {
        command: String,
        what: &'static str,
        source: std::io::Error,
    },
    #[error("plant command `{command}` exited or closed its pipes {when} (see its stderr above)")]
    Closed { command: String, when: &'static str },
    #[error("plant command `{command}`: {what}, got {line:?}")]
    BadReply {
        command: String,
        what: &'static str,
        line: String,
    },
}
