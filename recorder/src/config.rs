//! The recorder's TOML configuration: one leg of three joints, each an L298N
//! channel plus a quadrature encoder, and the loop/logging settings.
//!
//! Every table uses `deny_unknown_fields` so a typo in a key is an error, not a
//! silently ignored setting that leaves a motor misconfigured.

use minibot_log::Preset;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use minibot_log::EncoderDecoding;

use crate::{ConfigError, LoadConfigError};

/// The kernel's cap on a request's event buffer (GPIO_V2_LINES_MAX × 16).
pub const MAX_EVENT_BUFFER_SIZE: u32 = 1024;

/// The whole configuration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Control loop rate. Default 500 Hz; at most 1 kHz.
    #[serde(default = "default_loop_rate_hz")]
    pub loop_rate_hz: f64,
    /// PWM carrier frequency on the EN pins.
    #[serde(default = "default_pwm_frequency_hz")]
    pub pwm_frequency_hz: f64,
    /// Largest |duty| ever written, in (0, 1]. `--max-duty` can only lower it. With the default
    /// leg's encoders 0.6 uses 79 % of the GPIO input's edge budget (`encoder::check_edge_budget`).
    #[serde(default = "default_duty_limit")]
    pub duty_limit: f64,
    /// How often the MCAP chunk is closed and fdatasync'd: the most a power cut loses.
    #[serde(default = "default_flush_interval_secs")]
    pub flush_interval_secs: f64,
    /// Rate of the 3D leg transforms (`/tf`); 0 means every tick. Default 25 Hz: Foxglove's 3D
    /// panel interpolates between two transforms (and holds the last one while playing), the
    /// analyzer draws its 3D leg at this rate; 50 Hz would cost 4 B per tick more on disk.
    #[serde(default = "default_viz_rate_hz")]
    pub viz_rate_hz: f64,
    /// zstd level of the log's chunks, 1..=22. Default 19: 4 B per tick less than zstd's
    /// default 3 at 500 Hz, for ~8 ms of the writer thread's CPU per second of recording on a
    /// 2.6 GHz x86 core (~0.15 s/s on a Pi Zero 2 W's Cortex-A53, estimated) and a 0.6 MB zstd
    /// context (docs/recorder.md, "Bytes per tick"). Lower it on a Pi that is short of CPU
    /// (9: +3.6 B per tick, a sixth of the CPU).
    #[serde(default = "default_zstd_level")]
    pub zstd_level: u32,
    /// Loop stall time after which the watchdog stops the motors.
    #[serde(default = "default_watchdog_timeout_secs")]
    pub watchdog_timeout_secs: f64,
    /// Where `--out` relative names and default file names go.
    #[serde(default = "default_output_dir")]
    pub output_dir: String,
    /// Edge events the kernel buffers for the six encoder lines between two reads (the GPIO line
    /// request's `event_buffer_size`): a power of two, 16..=1024 (1024 is the kernel's cap and
    /// the default). When it is full the kernel drops the oldest events (counted as
    /// `missed_events`); the edge budget assumes it holds 20 ms of edges.
    #[serde(default = "default_event_buffer_size")]
    pub event_buffer_size: u32,
    /// The lock file that keeps one recorder per robot (`flock`, held for the whole run; it holds
    /// the running recorder's pid). The Pi backend always takes it; the sim only with `--lock`.
    /// `/run/lock` is world-writable (sticky) on Raspberry Pi OS, so no root is needed.
    #[serde(default = "default_lock_path")]
    pub lock_path: String,
    /// Nominal robot model (what the analyzer fits against).
    #[serde(default)]
    pub robot: RobotConfig,
    /// Real-time scheduling of the control-loop thread.
    #[serde(default)]
    pub realtime: RealtimeConfig,
    /// What keeps the motors and the bridges within their ratings: soft start, current guard,
    /// stall stop, braking at the soft limits.
    #[serde(default)]
    pub protection: ProtectionConfig,
    /// PID gains for `--hold`.
    #[serde(default)]
    pub hold: HoldConfig,
    /// Exactly three joints, M1 (index 0) to M3.
    #[serde(default = "default_joints")]
    pub joints: Vec<JointConfig>,
}

/// The nominal leg and driver supply.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotConfig {
    /// `"si"` (the real Mini-Bot leg in SI units) or `"paper"`.
    #[serde(
        default,
        deserialize_with = "deserialize_preset",
        serialize_with = "serialize_preset"
    )]
    pub preset: Preset,
    /// Motor supply voltage at the L298N's VS pin.
    #[serde(default = "default_supply_voltage_v")]
    pub supply_voltage_v: f64,
}

/// Real-time settings of the control-loop thread (`[realtime]`). Applied on the Pi (and with
/// `--realtime on` on the sim's real clock); only the control-loop thread is made real-time —
/// writer, live view, watchdog and the others stay at normal priority. Without the privilege
/// (CAP_SYS_NICE / an `rtprio` limit; CAP_IPC_LOCK or a large `memlock` limit) each request
/// degrades to a one-line note, unless `required`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RealtimeConfig {
    /// SCHED_FIFO priority of the control-loop thread, 1..=99; 0 keeps normal scheduling.
    /// Default 50 (rppal's software-PWM threads ask for SCHED_RR 99, above it; see docs).
    #[serde(default = "default_rt_priority")]
    pub priority: u8,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`: no page fault of the loop waits for the SD card.
    #[serde(default = "default_true")]
    pub lock_memory: bool,
    /// Pin the control-loop thread to this CPU (e.g. one kept free with `isolcpus=`); default:
    /// any CPU.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cpu: Option<usize>,
    /// Refuse to run (exit 1) when a request cannot be granted, instead of a note.
    #[serde(default)]
    pub required: bool,
}

/// Protection of the motors, bridges and joints (`[protection]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProtectionConfig {
    /// Soft start: the duty is scaled by t / `ramp_secs` over the first `ramp_secs` of a run.
    /// 0 turns it off. Default 0.25 s.
    #[serde(default = "default_ramp_secs")]
    pub ramp_secs: f64,
    /// Largest mean current per bridge channel, A, estimated from the duty and the joint speed
    /// with the nominal motor and L298N model; a duty whose estimate is above it is lowered to
    /// the largest that is not. Default 2 A, the L298's continuous rating per channel.
    #[serde(default = "default_current_limit_a")]
    pub current_limit_a: f64,
    /// A joint counts as stalled while its commanded |duty| is above this and it moves slower
    /// than `stall_speed_rad_s` on average; after `stall_secs` of that the run stops. Default
    /// 0.45. With `--hold` only the profile's part of the duty counts, or the whole duty when the
    /// PID is saturated at the duty limit (a target it cannot reach): holding still is its job.
    #[serde(default = "default_stall_duty")]
    pub stall_duty: f64,
    /// "Not moving": mean speed over the stall window below this, rad/s. Default 0.05.
    #[serde(default = "default_stall_speed_rad_s")]
    pub stall_speed_rad_s: f64,
    /// How long a stall may last before the run stops, s. Default 1.
    #[serde(default = "default_stall_secs")]
    pub stall_secs: f64,
    /// Deceleration a joint is assumed to manage when braking towards a soft limit, rad/s²: the
    /// limiter brakes once |q̇| exceeds √(2·a·distance to the limit). Lower is safer and slows
    /// joints earlier. Default 30.
    #[serde(default = "default_limit_decel_rad_s2")]
    pub limit_decel_rad_s2: f64,
    /// Braking duty per rad/s of speed above that allowed near a soft limit (capped at the duty
    /// limit). Default 0.3.
    #[serde(default = "default_limit_brake_duty_s_per_rad")]
    pub limit_brake_duty_s_per_rad: f64,
    /// Past a soft limit, duty per rad of overshoot that pushes the joint back (capped at the duty
    /// limit), so gravity or the other links cannot carry it on to its stop. Default 10 (0.2 duty
    /// at 0.02 rad past).
    #[serde(default = "default_limit_wall_duty_per_rad")]
    pub limit_wall_duty_per_rad: f64,
}

/// Position-hold PID gains; output is duty (fraction), input error in radians.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldConfig {
    #[serde(default = "default_kp")]
    pub kp_duty_per_rad: f64,
    #[serde(default = "default_ki")]
    pub ki_duty_per_rad_s: f64,
    #[serde(default = "default_kd")]
    pub kd_duty_s_per_rad: f64,
}

/// One joint: its L298N channel, its encoder and its motor's nominal parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointConfig {
    pub name: String,
    /// BCM pin driving the L298N ENx input with PWM.
    pub en_pin: u8,
    /// BCM pin driving IN1 (IN3 on channel B).
    pub in1_pin: u8,
    /// BCM pin driving IN2 (IN4 on channel B).
    pub in2_pin: u8,
    pub encoder_a_pin: u8,
    pub encoder_b_pin: u8,
    /// Quadrature cycles per MOTOR revolution (one cycle = 4 edges, 4 counts at x4). Pololu's
    /// "64 CPR" 37D encoder is 16 cycles.
    pub encoder_cycles_per_rev: u32,
    /// Output revolutions per motor revolution, inverted (50 for a 50:1 box).
    pub gear_ratio: f64,
    /// Swap IN1/IN2 so positive duty turns the joint in +q.
    #[serde(default)]
    pub motor_inverted: bool,
    /// Negate the counts so +q counts up.
    #[serde(default)]
    pub encoder_inverted: bool,
    /// `"x4"` (default: 4 counts per cycle), `"x2"` (both edges of A) or `"x1"` (one count per
    /// cycle). Counts per rad follow; the GPIO input takes every edge in every mode.
    #[serde(
        default,
        deserialize_with = "deserialize_decoding",
        serialize_with = "serialize_decoding"
    )]
    pub encoder_decoding: EncoderDecoding,
    /// EN pin PWM: `"hardware"` (the PWM peripheral; the pin must be routed to its channel by
    /// the `pwm`/`pwm-2chan` overlay, checked at start) or `"software"` (rppal's PWM thread).
    /// Default: hardware on 12/13/18/19 unless another joint asks for the pin's channel or an
    /// earlier one has it.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "deserialize_pwm_mode",
        serialize_with = "serialize_pwm_mode"
    )]
    pub pwm: Option<PwmMode>,
    /// Soft limits, rad: at a limit the duty that drives further into it is cut (and the joint
    /// braked before it, see `[protection]`). Default: 0.1 rad inside the leg's mechanical range
    /// ([`LEG_RANGE_RAD`]): ±2.2, ±2.2, ±2.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_q_rad: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_q_rad: Option<f64>,
    #[serde(default)]
    pub motor: MotorConfig,
}

/// How an EN pin makes its PWM.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PwmMode {
    Hardware,
    Software,
}

impl PwmMode {
    pub fn as_str(self) -> &'static str {
        match self {
            PwmMode::Hardware => "hardware",
            PwmMode::Software => "software",
        }
    }
}

/// The Mini-Bot leg's mechanical range per joint (hip_roll, hip_pitch, knee), rad: where the
/// links hit their stops (the MuJoCo plant's stops, tests/plant; the sim leg's hard stops).
pub const LEG_RANGE_RAD: [(f64, f64); crate::JOINT_COUNT] = [(-2.3, 2.3), (-2.3, 2.3), (-2.6, 2.6)];

/// How far inside [`LEG_RANGE_RAD`] the default soft limits are, rad.
pub const SOFT_LIMIT_MARGIN_RAD: f64 = 0.1;

/// The default soft limits, [`LEG_RANGE_RAD`] less [`SOFT_LIMIT_MARGIN_RAD`] (written out, so
/// the config prints 2.2, not 2.1999999999999997).
const DEFAULT_SOFT_LIMITS_RAD: [(f64, f64); crate::JOINT_COUNT] =
    [(-2.2, 2.2), (-2.2, 2.2), (-2.5, 2.5)];

/// The default soft limits of joint `index` (min, max), rad.
pub fn default_soft_limits_rad(index: usize) -> (f64, f64) {
    DEFAULT_SOFT_LIMITS_RAD[index.min(crate::JOINT_COUNT - 1)]
}

#[cfg(test)]
mod soft_limit_tests {
    use super::*;

    #[test]
    fn the_default_soft_limits_are_the_margin_inside_the_range() {
        for (j, &(lo, hi)) in LEG_RANGE_RAD.iter().enumerate() {
            let (min, max) = default_soft_limits_rad(j);
            assert!((min - lo - SOFT_LIMIT_MARGIN_RAD).abs() < 1e-12);
            assert!((hi - max - SOFT_LIMIT_MARGIN_RAD).abs() < 1e-12);
        }
    }
}

/// Nominal DC motor parameters (datasheet), referred to the motor shaft; the
/// gear ratio is the joint's `gear_ratio`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorConfig {
    pub resistance_ohm: f64,
    pub torque_constant_nm_per_a: f64,
    /// Gearbox efficiency in (0, 1].
    pub efficiency: f64,
    /// Current drawn at no load: the motor's own friction.
    pub no_load_current_a: f64,
    pub rotor_inertia_kg_m2: f64,
}

impl Default for MotorConfig {
    /// The Pololu 37D 12 V 50:1 figures the dynamics crate derives.
    fn default() -> Self {
        let m = dynamics::GearMotor::pololu_37d_50_1();
        MotorConfig {
            resistance_ohm: m.resistance_ohm,
            torque_constant_nm_per_a: m.torque_constant_nm_per_a,
            efficiency: m.efficiency,
            no_load_current_a: m.no_load_current_a,
            rotor_inertia_kg_m2: m.rotor_inertia_kg_m2,
        }
    }
}

impl MotorConfig {
    /// The dynamics crate's motor for this joint.
    pub fn gear_motor(&self, gear_ratio: f64) -> dynamics::GearMotor {
        dynamics::GearMotor {
            resistance_ohm: self.resistance_ohm,
            torque_constant_nm_per_a: self.torque_constant_nm_per_a,
            gear_ratio,
            efficiency: self.efficiency,
            no_load_current_a: self.no_load_current_a,
            rotor_inertia_kg_m2: self.rotor_inertia_kg_m2,
        }
    }
}

fn default_loop_rate_hz() -> f64 {
    500.0
}
fn default_pwm_frequency_hz() -> f64 {
    1000.0
}
fn default_duty_limit() -> f64 {
    0.6
}
fn default_flush_interval_secs() -> f64 {
    0.25
}
fn default_viz_rate_hz() -> f64 {
    25.0
}
fn default_zstd_level() -> u32 {
    19
}
fn default_watchdog_timeout_secs() -> f64 {
    0.1
}
fn default_event_buffer_size() -> u32 {
    MAX_EVENT_BUFFER_SIZE
}
fn default_lock_path() -> String {
    "/run/lock/minibot-recorder.lock".to_string()
}
fn default_rt_priority() -> u8 {
    50
}
fn default_true() -> bool {
    true
}
fn default_ramp_secs() -> f64 {
    0.25
}
fn default_current_limit_a() -> f64 {
    dynamics::L298Driver::CONTINUOUS_CURRENT_A
}
fn default_stall_duty() -> f64 {
    0.45
}
fn default_stall_speed_rad_s() -> f64 {
    0.05
}
fn default_stall_secs() -> f64 {
    1.0
}
fn default_limit_decel_rad_s2() -> f64 {
    30.0
}
fn default_limit_brake_duty_s_per_rad() -> f64 {
    0.3
}
fn default_limit_wall_duty_per_rad() -> f64 {
    10.0
}
fn deserialize_pwm_mode<'de, D: Deserializer<'de>>(d: D) -> Result<Option<PwmMode>, D::Error> {
    match String::deserialize(d)?.as_str() {
        "hardware" => Ok(Some(PwmMode::Hardware)),
        "software" => Ok(Some(PwmMode::Software)),
        other => Err(serde::de::Error::custom(format!(
            "pwm: expected \"hardware\" or \"software\", got {other:?}"
        ))),
    }
}
fn serialize_pwm_mode<S: Serializer>(mode: &Option<PwmMode>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(mode.map_or("hardware", PwmMode::as_str))
}
fn default_output_dir() -> String {
    ".".to_string()
}
fn deserialize_preset<'de, D: Deserializer<'de>>(d: D) -> Result<Preset, D::Error> {
    let name = String::deserialize(d)?;
    name.parse()
        .map_err(|e| serde::de::Error::custom(format!("robot.preset: {e}")))
}

fn deserialize_decoding<'de, D: Deserializer<'de>>(d: D) -> Result<EncoderDecoding, D::Error> {
    let name = String::deserialize(d)?;
    name.parse()
        .map_err(|e| serde::de::Error::custom(format!("encoder_decoding: {e}")))
}

fn serialize_decoding<S: Serializer>(decoding: &EncoderDecoding, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(decoding.as_str())
}

fn serialize_preset<S: Serializer>(preset: &Preset, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(&preset.to_string())
}
fn default_supply_voltage_v() -> f64 {
    12.0
}
// Tuned on the sim leg: the hip-roll joint carries the whole leg, so the
// integral term supplies ~0.35 duty of gravity hold within about a second.
fn default_kp() -> f64 {
    5.0
}
fn default_ki() -> f64 {
    5.0
}
fn default_kd() -> f64 {
    0.02
}

impl Default for RobotConfig {
    fn default() -> Self {
        RobotConfig {
            preset: Preset::default(),
            supply_voltage_v: default_supply_voltage_v(),
        }
    }
}

impl Default for RealtimeConfig {
    fn default() -> Self {
        RealtimeConfig {
            priority: default_rt_priority(),
            lock_memory: true,
            cpu: None,
            required: false,
        }
    }
}

impl Default for ProtectionConfig {
    fn default() -> Self {
        ProtectionConfig {
            ramp_secs: default_ramp_secs(),
            current_limit_a: default_current_limit_a(),
            stall_duty: default_stall_duty(),
            stall_speed_rad_s: default_stall_speed_rad_s(),
            stall_secs: default_stall_secs(),
            limit_decel_rad_s2: default_limit_decel_rad_s2(),
            limit_brake_duty_s_per_rad: default_limit_brake_duty_s_per_rad(),
            limit_wall_duty_per_rad: default_limit_wall_duty_per_rad(),
        }
    }
}

impl Default for HoldConfig {
    fn default() -> Self {
        HoldConfig {
            kp_duty_per_rad: default_kp(),
            ki_duty_per_rad_s: default_ki(),
            kd_duty_s_per_rad: default_kd(),
        }
    }
}

/// The default BCM pin map from the wiring guide (EN 12/13 have hardware PWM
/// on a Pi 3B+/4; 18 shares channel 0 with 12 so it runs software PWM).
fn default_joints() -> Vec<JointConfig> {
    let joint = |index: usize, name: &str, en, in1, in2, a, b| JointConfig {
        name: name.to_string(),
        en_pin: en,
        in1_pin: in1,
        in2_pin: in2,
        encoder_a_pin: a,
        encoder_b_pin: b,
        encoder_cycles_per_rev: 16,
        gear_ratio: 50.0,
        motor_inverted: false,
        encoder_inverted: false,
        encoder_decoding: EncoderDecoding::X4,
        pwm: None,
        min_q_rad: Some(default_soft_limits_rad(index).0),
        max_q_rad: Some(default_soft_limits_rad(index).1),
        motor: MotorConfig::default(),
    };
    vec![
        joint(0, "hip_roll", 12, 22, 23, 5, 6),
        joint(1, "hip_pitch", 13, 24, 25, 16, 17),
        joint(2, "knee", 18, 20, 21, 26, 27),
    ]
}

impl Default for Config {
    fn default() -> Self {
        Config {
            loop_rate_hz: default_loop_rate_hz(),
            pwm_frequency_hz: default_pwm_frequency_hz(),
            duty_limit: default_duty_limit(),
            flush_interval_secs: default_flush_interval_secs(),
            viz_rate_hz: default_viz_rate_hz(),
            zstd_level: default_zstd_level(),
            watchdog_timeout_secs: default_watchdog_timeout_secs(),
            output_dir: default_output_dir(),
            event_buffer_size: default_event_buffer_size(),
            lock_path: default_lock_path(),
            robot: RobotConfig::default(),
            realtime: RealtimeConfig::default(),
            protection: ProtectionConfig::default(),
            hold: HoldConfig::default(),
            joints: default_joints(),
        }
    }
}

impl Config {
    /// Reads and validates the config at `path`, or the built-in default; with its TOML text (the
    /// default serialised), which the recording attaches.
    pub fn load(path: Option<&std::path::Path>) -> Result<(Config, String), LoadConfigError> {
        let Some(path) = path else {
            let config = Config::default();
            let text = config.to_toml_string();
            return Ok((config, text));
        };
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| LoadConfigError::Read {
            path: shown.clone(),
            source,
        })?;
        let config = Config::from_toml_str(&text).map_err(|source| LoadConfigError::Invalid {
            path: shown,
            source,
        })?;
        Ok((config, text))
    }

    /// The nominal leg of the config's preset.
    pub fn nominal_leg(&self) -> dynamics::LegParams {
        dynamics::LegParams::preset(self.robot.preset)
    }

    /// The URDF of the configured leg (links named like the recording's `/tf` frames) or, with
    /// `robot`, of the four-legged robot.
    pub fn urdf(&self, robot: bool) -> String {
        let leg = self.nominal_leg();
        // A validated config has exactly JOINT_COUNT joints.
        let names = std::array::from_fn(|j| self.joints[j].name.as_str());
        if robot {
            minibot_log::robot_urdf(&leg, &dynamics::BodyParams::default(), names)
        } else {
            minibot_log::leg_urdf(&leg, names)
        }
    }

    /// Parses and validates TOML text. Nothing touches hardware here, so a bad
    /// file is rejected before any pin is configured.
    pub fn from_toml_str(text: &str) -> Result<Config, ConfigError> {
        let config: Config = toml::from_str(text).map_err(|e| {
            // The line, so a bad value (e.g. `encoder_decoding = "x3"`) is found at once.
            let line = e.span().map(|s| {
                text.as_bytes()[..s.start.min(text.len())]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count()
                    + 1
            });
            ConfigError::Parse(match line {
                Some(l) => format!("line {l}: {}", e.message()),
                None => e.message().to_string(),
            })
        })?;
        config.validate()?;
        Ok(config)
    }

    /// The configuration as TOML (the built-in default is printed this way).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("config always serialises")
    }

    /// How each joint's EN pin makes its PWM: the `pwm` key, or by default hardware on a pin with
    /// a PWM channel (12/13/18/19) that no joint asks for explicitly and no earlier joint uses,
    /// software otherwise.
    pub fn pwm_modes(&self) -> [PwmMode; crate::JOINT_COUNT] {
        let route = |j: usize| crate::pwm_routing::pwm_route(self.joints[j].en_pin);
        let mut taken: Vec<_> = (0..crate::JOINT_COUNT)
            .filter(|&j| self.joints[j].pwm == Some(PwmMode::Hardware))
            .filter_map(|j| route(j).map(|r| r.channel))
            .collect();
        std::array::from_fn(|j| match (self.joints[j].pwm, route(j)) {
            (Some(mode), _) => mode,
            (None, Some(r)) if !taken.contains(&r.channel) => {
                taken.push(r.channel);
                PwmMode::Hardware
            }
            (None, _) => PwmMode::Software,
        })
    }

    /// Each joint's soft limits (min, max), rad: the config's, or the defaults.
    pub fn soft_limits_rad(&self) -> [(f64, f64); crate::JOINT_COUNT] {
        std::array::from_fn(|j| {
            let (lo, hi) = default_soft_limits_rad(j);
            let jc = &self.joints[j];
            (jc.min_q_rad.unwrap_or(lo), jc.max_q_rad.unwrap_or(hi))
        })
    }

    /// Loop period in nanoseconds.
    pub fn loop_period_nanos(&self) -> u64 {
        (1e9 / self.loop_rate_hz).round() as u64
    }
}

impl JointConfig {
    /// Counts per output revolution: cycles × counts per cycle of the decoding mode (x4: 4,
    /// x2: 2, x1: 1) × gear ratio.
    pub fn counts_per_output_rev(&self) -> f64 {
        f64::from(self.encoder_cycles_per_rev)
            * f64::from(self.encoder_decoding.counts_per_cycle())
            * self.gear_ratio
    }

    /// Counts per radian of joint angle.
    pub fn counts_per_rad(&self) -> f64 {
        self.counts_per_output_rev() / std::f64::consts::TAU
    }

    /// Joint angle from (already direction-corrected) counts.
    pub fn angle_rad_from_counts(&self, counts: i64) -> f64 {
        counts as f64 / self.counts_per_rad()
    }
}
