//! Validation of a parsed [`Config`]: everything that could make the hardware
//! misbehave is checked here, before the backend opens a single pin.

use std::collections::BTreeMap;

use crate::{Config, ConfigError, JOINT_COUNT};

/// Highest loop rate the recorder supports (the 1 kHz ceiling).
pub const MAX_LOOP_RATE_HZ: f64 = 1000.0;

/// zstd's levels (`zstd_level`; its negative "fast" levels are not offered).
pub const MIN_ZSTD_LEVEL: u32 = 1;
pub const MAX_ZSTD_LEVEL: u32 = 22;

/// Highest SCHED_FIFO priority Linux has.
pub const MAX_RT_PRIORITY: u8 = 99;

/// CPU numbers a `cpu_set_t` can name (CPU_SETSIZE).
const MAX_CPUS: usize = 1024;

/// Pins that must never be driven: the HAT ID EEPROM, I2C and the UART console.
fn reserved_reason(pin: u8) -> Option<&'static str> {
    match pin {
        0 | 1 => Some("HAT ID EEPROM (ID_SD/ID_SC)"),
        2 | 3 => Some("I2C1 SDA/SCL"),
        14 | 15 => Some("UART TXD/RXD"),
        _ => None,
    }
}

impl Config {
    /// Checks the whole configuration; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.joints.len() != JOINT_COUNT {
            return Err(ConfigError::JointCount {
                expected: JOINT_COUNT,
                found: self.joints.len(),
            });
        }
        if !(self.loop_rate_hz > 0.0 && self.loop_rate_hz <= MAX_LOOP_RATE_HZ) {
            return Err(ConfigError::LoopRateOutOfRange {
                key: "loop_rate_hz".into(),
                value: self.loop_rate_hz,
                max_hz: MAX_LOOP_RATE_HZ,
            });
        }
        check_duty_limit("duty_limit", self.duty_limit)?;
        positive("pwm_frequency_hz", self.pwm_frequency_hz)?;
        positive("flush_interval_secs", self.flush_interval_secs)?;
        positive("watchdog_timeout_secs", self.watchdog_timeout_secs)?;
        non_negative("viz_rate_hz", self.viz_rate_hz)?;
        if !(MIN_ZSTD_LEVEL..=MAX_ZSTD_LEVEL).contains(&self.zstd_level) {
            return Err(ConfigError::ZstdLevel {
                key: "zstd_level".into(),
                value: self.zstd_level,
                min: MIN_ZSTD_LEVEL,
                max: MAX_ZSTD_LEVEL,
            });
        }
        let max = crate::config::MAX_EVENT_BUFFER_SIZE;
        let n = self.event_buffer_size;
        if !(n.is_power_of_two() && (16..=max).contains(&n)) {
            // The kernel rounds other sizes up to a power of two and caps them at 1024 without
            // saying so; the budget must be computed for the buffer the kernel really has.
            return Err(ConfigError::EventBufferSize {
                key: "event_buffer_size".into(),
                value: n,
                max,
            });
        }
        if self.lock_path.is_empty() {
            return Err(ConfigError::Empty {
                key: "lock_path".into(),
            });
        }
        let rt = &self.realtime;
        if rt.priority > MAX_RT_PRIORITY {
            return Err(ConfigError::RtPriority {
                key: "realtime.priority".into(),
                value: rt.priority,
                max: MAX_RT_PRIORITY,
            });
        }
        if let Some(cpu) = rt.cpu
            && cpu >= MAX_CPUS
        {
            return Err(ConfigError::CpuOutOfRange {
                key: "realtime.cpu".into(),
                value: cpu,
                max: MAX_CPUS,
            });
        }
        let p = &self.protection;
        non_negative("protection.ramp_secs", p.ramp_secs)?;
        positive("protection.current_limit_a", p.current_limit_a)?;
        check_duty_limit("protection.stall_duty", p.stall_duty)?;
        non_negative("protection.stall_speed_rad_s", p.stall_speed_rad_s)?;
        positive("protection.stall_secs", p.stall_secs)?;
        positive("protection.limit_decel_rad_s2", p.limit_decel_rad_s2)?;
        non_negative(
            "protection.limit_brake_duty_s_per_rad",
            p.limit_brake_duty_s_per_rad,
        )?;
        non_negative(
            "protection.limit_wall_duty_per_rad",
            p.limit_wall_duty_per_rad,
        )?;
        positive("robot.supply_voltage_v", self.robot.supply_voltage_v)?;
        non_negative("hold.kp_duty_per_rad", self.hold.kp_duty_per_rad)?;
        non_negative("hold.ki_duty_per_rad_s", self.hold.ki_duty_per_rad_s)?;
        non_negative("hold.kd_duty_s_per_rad", self.hold.kd_duty_s_per_rad)?;

        let mut used: BTreeMap<u8, String> = BTreeMap::new();
        let mut hardware_channels: BTreeMap<u8, String> = BTreeMap::new();
        for (index, joint) in self.joints.iter().enumerate() {
            let prefix = format!("joints[{index}]");
            // Names become URDF names, Rerun entity paths and table columns: no escaping anywhere.
            minibot_log::check_name(&joint.name).map_err(|source| ConfigError::BadName {
                key: format!("{prefix}.name"),
                source,
            })?;
            if let Some(first) = self.joints[..index]
                .iter()
                .position(|j| j.name == joint.name)
            {
                return Err(ConfigError::NameReused {
                    name: joint.name.clone(),
                    first_key: format!("joints[{first}].name"),
                    second_key: format!("{prefix}.name"),
                });
            }
            let pins = [
                ("en_pin", joint.en_pin),
                ("in1_pin", joint.in1_pin),
                ("in2_pin", joint.in2_pin),
                ("encoder_a_pin", joint.encoder_a_pin),
                ("encoder_b_pin", joint.encoder_b_pin),
            ];
            for (name, pin) in pins {
                let key = format!("{prefix}.{name}");
                if let Some(reason) = reserved_reason(pin) {
                    return Err(ConfigError::PinReserved { key, pin, reason });
                }
                if pin > 27 {
                    return Err(ConfigError::PinOutOfRange { key, pin });
                }
                if let Some(first_key) = used.get(&pin) {
                    return Err(ConfigError::PinReused {
                        pin,
                        first_key: first_key.clone(),
                        second_key: key,
                    });
                }
                used.insert(pin, key);
            }
            if joint.encoder_cycles_per_rev == 0 {
                return Err(ConfigError::EncoderCyclesZero {
                    key: format!("{prefix}.encoder_cycles_per_rev"),
                    value: joint.encoder_cycles_per_rev,
                });
            }
            positive(&format!("{prefix}.gear_ratio"), joint.gear_ratio)?;
            if joint.pwm == Some(crate::PwmMode::Hardware) {
                let key = format!("{prefix}.pwm");
                let Some(route) = crate::pwm_routing::pwm_route(joint.en_pin) else {
                    return Err(ConfigError::PwmNoChannel {
                        key,
                        pin_key: format!("{prefix}.en_pin"),
                        pin: joint.en_pin,
                    });
                };
                if let Some(first_key) = hardware_channels.get(&route.channel.index()) {
                    return Err(ConfigError::PwmChannelTwice {
                        channel: format!("PWM{}", route.channel.index()),
                        first_key: first_key.clone(),
                        second_key: key,
                    });
                }
                hardware_channels.insert(route.channel.index(), key);
            }
            let (min, max) = self.soft_limits_rad()[index];
            if !(min.is_finite() && max.is_finite() && min < max) {
                return Err(ConfigError::SoftLimits {
                    min_key: format!("{prefix}.min_q_rad"),
                    min,
                    max_key: format!("{prefix}.max_q_rad"),
                    max,
                });
            }
            let m = &joint.motor;
            positive(&format!("{prefix}.motor.resistance_ohm"), m.resistance_ohm)?;
            positive(
                &format!("{prefix}.motor.torque_constant_nm_per_a"),
                m.torque_constant_nm_per_a,
            )?;
            if !(m.efficiency > 0.0 && m.efficiency <= 1.0) {
                return Err(ConfigError::FractionOutOfRange {
                    key: format!("{prefix}.motor.efficiency"),
                    value: m.efficiency,
                });
            }
            non_negative(
                &format!("{prefix}.motor.no_load_current_a"),
                m.no_load_current_a,
            )?;
            non_negative(
                &format!("{prefix}.motor.rotor_inertia_kg_m2"),
                m.rotor_inertia_kg_m2,
            )?;
        }
        Ok(())
    }
}

/// Checks a duty limit (config key or `--max-duty`) is in (0, 1].
pub fn check_duty_limit(key: &str, value: f64) -> Result<(), ConfigError> {
    if value > 0.0 && value <= 1.0 {
        Ok(())
    } else {
        Err(ConfigError::FractionOutOfRange {
            key: key.into(),
            value,
        })
    }
}

fn positive(key: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::NotPositive {
            key: key.into(),
            value,
        })
    }
}

fn non_negative(key: &str, value: f64) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::Negative {
            key: key.into(),
            value,
        })
    }
}
