//! L298N H-bridge logic. Datasheet truth table (per bridge, Ven = EN pin):
//!
//! | EN | IN1 | IN2 | motor                |
//! |----|-----|-----|----------------------|
//! | H  | H   | L   | forward              |
//! | H  | L   | H   | reverse              |
//! | H  | x   | = x | fast stop (brake)    |
//! | L  | x   | x   | free-running (coast) |
//!
//! PWM goes on EN ("fast decay": the off phase coasts), so a signed duty maps to
//! a direction pair and an EN duty. Off is EN 0 with both IN low: coast, and no
//! pin left high.

use crate::{HIGH, HardwareError, JointConfig, LOW, Level, MotorOutput, PinSink};

/// The three inputs of one bridge channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeCommand {
    pub en_duty: f64,
    pub in1: Level,
    pub in2: Level,
}

impl BridgeCommand {
    /// Duty 0 and both direction pins low.
    pub const OFF: BridgeCommand = BridgeCommand {
        en_duty: 0.0,
        in1: LOW,
        in2: LOW,
    };

    /// Maps a signed duty to the bridge inputs; `inverted` swaps IN1/IN2 for a
    /// motor wired the other way round. |duty| is clamped to 1.
    pub fn from_signed_duty(duty: f64, inverted: bool) -> BridgeCommand {
        if duty == 0.0 || !duty.is_finite() {
            return BridgeCommand::OFF;
        }
        let forward = (duty > 0.0) != inverted;
        BridgeCommand {
            en_duty: duty.abs().min(1.0),
            in1: if forward { HIGH } else { LOW },
            in2: if forward { LOW } else { HIGH },
        }
    }

    /// Signed duty this command applies to the motor terminals, as wired
    /// (brake and coast both give 0). Used by the simulated leg.
    pub fn applied_duty(&self, inverted: bool) -> f64 {
        let sign = match (self.in1, self.in2) {
            (true, false) => 1.0,
            (false, true) => -1.0,
            _ => 0.0,
        };
        let sign = if inverted { -sign } else { sign };
        sign * self.en_duty
    }
}

/// The pins of one channel and what was last written to them.
#[derive(Debug, Clone)]
struct Channel {
    en_pin: u8,
    in1_pin: u8,
    in2_pin: u8,
    inverted: bool,
    last: BridgeCommand,
}

/// [`MotorOutput`] for three L298N channels on any [`PinSink`].
///
/// Write order on a change: EN to 0 first when the direction changes (never
/// drive through a half-switched direction pair), then the IN pins that
/// changed, then the new EN duty.
pub struct BridgeOutputs<P: PinSink> {
    pins: P,
    channels: Vec<Channel>,
}

impl<P: PinSink> BridgeOutputs<P> {
    /// Takes the pins, assumed already created low (see the backends).
    pub fn new(pins: P, joints: &[JointConfig]) -> BridgeOutputs<P> {
        let channels = joints
            .iter()
            .map(|j| Channel {
                en_pin: j.en_pin,
                in1_pin: j.in1_pin,
                in2_pin: j.in2_pin,
                inverted: j.motor_inverted,
                last: BridgeCommand::OFF,
            })
            .collect();
        BridgeOutputs { pins, channels }
    }

    /// The pin sink (tests and the sim inspect it).
    pub fn pins(&self) -> &P {
        &self.pins
    }

    /// Last command per joint.
    pub fn last_commands(&self) -> Vec<BridgeCommand> {
        self.channels.iter().map(|c| c.last).collect()
    }
}

impl<P: PinSink> MotorOutput for BridgeOutputs<P> {
    fn set_duty(&mut self, joint: usize, duty: f64) -> Result<(), HardwareError> {
        let count = self.channels.len();
        let ch = self
            .channels
            .get_mut(joint)
            .ok_or(HardwareError::NoSuchJoint { joint, count })?;
        let next = BridgeCommand::from_signed_duty(duty, ch.inverted);
        let prev = ch.last;
        let direction_changes = prev.in1 != next.in1 || prev.in2 != next.in2;
        if direction_changes && prev.en_duty != 0.0 {
            self.pins.set_duty(ch.en_pin, 0.0)?;
            ch.last.en_duty = 0.0;
        }
        if prev.in1 != next.in1 {
            self.pins.set_level(ch.in1_pin, next.in1)?;
            ch.last.in1 = next.in1;
        }
        if prev.in2 != next.in2 {
            self.pins.set_level(ch.in2_pin, next.in2)?;
            ch.last.in2 = next.in2;
        }
        if ch.last.en_duty != next.en_duty {
            self.pins.set_duty(ch.en_pin, next.en_duty)?;
        }
        ch.last = next;
        Ok(())
    }

    fn all_off(&mut self) -> Result<(), HardwareError> {
        // Try every pin even if one fails, then report the first failure.
        let mut first_error = None;
        for ch in &mut self.channels {
            for result in [
                self.pins.set_duty(ch.en_pin, 0.0),
                self.pins.set_level(ch.in1_pin, LOW),
                self.pins.set_level(ch.in2_pin, LOW),
            ] {
                if let Err(e) = result {
                    first_error.get_or_insert(e);
                }
            }
            ch.last = BridgeCommand::OFF;
        }
        first_error.map_or(Ok(()), Err)
    }
}
