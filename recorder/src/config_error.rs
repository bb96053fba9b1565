//! Errors in the configuration file or the command-line limits. Each names the
//! offending key and its value so the user can fix the file without guessing.

/// A configuration that must be rejected before any pin is touched.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot parse the config: {0}")]
    Parse(String),
    #[error("`joints` must list exactly {expected} joints, found {found}")]
    JointCount { expected: usize, found: usize },
    #[error("BCM pin {pin} is used twice: by `{first_key}` and by `{second_key}`")]
    PinReused {
        pin: u8,
        first_key: String,
        second_key: String,
    },
    #[error("`{key}` = {pin} is a reserved pin ({reason})")]
    PinReserved {
        key: String,
        pin: u8,
        reason: &'static str,
    },
    #[error("`{key}` = {pin} is not a BCM GPIO of the 40-pin header (0..=27)")]
    PinOutOfRange { key: String, pin: u8 },
    #[error("`{key}` = {value} must be at least 1 (quadrature cycles per motor revolution)")]
    EncoderCyclesZero { key: String, value: u32 },
    #[error("`{key}` = {value} is outside (0, 1]")]
    FractionOutOfRange { key: String, value: f64 },
    #[error("`{key}` = {value} Hz is outside (0, {max_hz}]")]
    LoopRateOutOfRange {
        key: String,
        value: f64,
        max_hz: f64,
    },
    #[error("`{key}` = {value} must be a finite number > 0")]
    NotPositive { key: String, value: f64 },
    #[error("`{key}` = {value} must be a finite number >= 0")]
    Negative { key: String, value: f64 },
    #[error("`{key}` = {value} must be a power of two from 16 to {max} (kernel events)")]
    EventBufferSize { key: String, value: u32, max: u32 },
    #[error("joint name {name:?} is used twice: by `{first_key}` and by `{second_key}`")]
    NameReused {
        name: String,
        first_key: String,
        second_key: String,
    },
    #[error("`{min_key}` = {min} must be finite and below `{max_key}` = {max} (soft limits, rad)")]
    SoftLimits {
        min_key: String,
        min: f64,
        max_key: String,
        max: f64,
    },
    #[error(
        "`{key}` = \"hardware\" but `{pin_key}` = {pin} has no hardware PWM channel (only BCM 12/18 \
         → PWM0 and 13/19 → PWM1 do); use \"software\" or move the EN pin"
    )]
    PwmNoChannel {
        key: String,
        pin_key: String,
        pin: u8,
    },
    #[error(
        "`{first_key}` and `{second_key}` both want hardware PWM channel {channel} (they would \
         output the same signal); set `pwm = \"software\"` on one of them"
    )]
    PwmChannelTwice {
        channel: String,
        first_key: String,
        second_key: String,
    },
    #[error("`{key}` = {value} is outside 0..={max} (0 = normal scheduling)")]
    RtPriority { key: String, value: u8, max: u8 },
    #[error("`{key}` = {value} is not a CPU number (0..{max})")]
    CpuOutOfRange {
        key: String,
        value: usize,
        max: usize,
    },
    #[error("`{key}` = {value} is not a zstd level ({min}..={max})")]
    ZstdLevel {
        key: String,
        value: u32,
        min: u32,
        max: u32,
    },
    #[error("`{key}` must not be empty")]
    Empty { key: String },
    #[error("`{key}`: {source}")]
    BadName {
        key: String,
        source: minibot_log::NameError,
    },
}

/// Why a config file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadConfigError {
    #[error("reading config {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("invalid config {path}: {source}")]
    Invalid { path: String, source: ConfigError },
}
