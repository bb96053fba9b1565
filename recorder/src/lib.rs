//! Mini-Bot leg recorder: drives the three motors of a leg through L298N
//! bridges (Raspberry Pi, feature `rpi`) or a simulated leg, and logs the
//! commanded duty and the encoder readings to MCAP.
//!
//! The file format (topics, messages, metadata and their codec, the reader) is the
//! `minibot-log` crate; this crate writes it.

mod backend;
mod clock;
mod config;
mod config_error;
mod control_loop;
mod hardware;
mod hardware_error;
mod l298n;
mod log_error;
mod log_record;
mod log_writer;
mod pid;
mod profile;
pub mod profile_sysid;
pub mod protection;
pub mod pwm_routing;
pub mod realtime;
mod record;
pub mod run_lock;
mod run_metadata;
mod safety;
mod status_line;
pub mod stderr;
mod stop_flags;
mod validate;
mod watchdog;

pub mod encoder;
pub mod live;
pub mod sim;

#[cfg(feature = "rpi")]
pub mod rpi;

pub use backend::{
    Backend, BackendChoice, BackendKind, NoRpiFeature, SimSetup, open_backend, rpi_available,
};
pub use clock::{MonotonicClock, monotonic_nanos, realtime_minus_monotonic_nanos, realtime_nanos};
pub use config::{
    Config, HoldConfig, JointConfig, LEG_RANGE_RAD, MotorConfig, ProtectionConfig, PwmMode,
    RealtimeConfig, RobotConfig, SOFT_LIMIT_MARGIN_RAD, default_soft_limits_rad,
};
pub use config_error::{ConfigError, LoadConfigError};
pub use control_loop::{
    DUTY_STEP, ExitReason, InjectedFault, JointCalibration, LoopIo, LoopOutcome, LoopSettings,
    Status, quantise_duty, run_loop,
};
pub use encoder::{EncoderDecoding, check_edge_budget};
pub use hardware::{
    Clock, EncoderInput, EncoderSample, HIGH, LOW, Level, MotorOutput, OffSwitch, PinSink,
};
pub use hardware_error::{HardwareError, PlantProcessError};
pub use l298n::{BridgeCommand, BridgeOutputs};
pub use log_error::LogError;
pub use log_record::{LogItem, LoopWindow, TickRecord, fill_joints_message, loop_message};
pub use log_writer::{
    FileHeader, LogHandle, RecordTap, Sent, TransformFn, WriterOptions, WriterReport, part_path,
};
pub use pid::PidHold;
pub use profile::{CsvProfile, Profile, ProfileError, ProfileKind};
pub use record::{
    DEFAULT_LIVE_BIND, IDEAL_ENCODER_CYCLES_PER_REV, JointValues, LiveArgs, OutputPlan, PlanError,
    RealtimeChoice, RecordArgs, RunError, RunPlan, RunReport, SIM_FIXED_START_MONOTONIC_NANOS,
    SimPlan, record,
};
pub use run_metadata::{
    RunInfo, calibration_record, joint_names, nominal_actuators, recorder_record, robot_record,
};
pub use safety::{MotorsOffGuard, SafeMotors, first_panic, install_panic_stop, panic_message};
pub use stop_flags::{StopFlags, StopReason};
pub use validate::{MAX_LOOP_RATE_HZ, check_duty_limit};
pub use watchdog::{Heartbeat, Watchdog};

// One joint count for the whole toolkit: the format's.
use minibot_log::JOINT_COUNT;
