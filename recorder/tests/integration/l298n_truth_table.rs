//! The L298N sequencing against the datasheet truth table, with a scripted
//! pin mock: every expected pin write is listed here by hand (not derived
//! from src), in order, and the mock checks all of them happened.

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use recorder::{BridgeCommand, BridgeOutputs, Config, HardwareError, MotorOutput, PinSink};

#[derive(Debug, Clone, PartialEq)]
enum Call {
    Level(u8, bool),
    Duty(u8, f64),
}

/// Pops the next expected call on every write and fails on any mismatch.
#[derive(Clone)]
struct ScriptedPins {
    expected: Arc<Mutex<VecDeque<Call>>>,
}

impl ScriptedPins {
    fn new(calls: &[Call]) -> ScriptedPins {
        ScriptedPins {
            expected: Arc::new(Mutex::new(calls.iter().cloned().collect())),
        }
    }
    fn check(&self, got: Call) {
        let want = self.expected.lock().unwrap().pop_front();
        assert_eq!(want.as_ref(), Some(&got), "unexpected pin write");
    }
    fn assert_done(&self) {
        let left = self.expected.lock().unwrap();
        assert!(
            left.is_empty(),
            "expected pin writes never happened: {left:?}"
        );
    }
}

impl PinSink for ScriptedPins {
    fn set_level(&mut self, pin: u8, level: bool) -> Result<(), HardwareError> {
        self.check(Call::Level(pin, level));
        Ok(())
    }
    fn set_duty(&mut self, pin: u8, duty: f64) -> Result<(), HardwareError> {
        self.check(Call::Duty(pin, duty));
        Ok(())
    }
}

const H: bool = true;
const L: bool = false;

/// Datasheet: EN=H, IN1=H, IN2=L forward; IN1=L, IN2=H reverse; EN=L coast.
/// Pin map M1: EN 12, IN1 22, IN2 23 (the default BCM map).
#[test]
fn forward_reverse_and_off_follow_the_truth_table() {
    use Call::*;
    let script = ScriptedPins::new(&[
        // +0.5: forward = IN1 H, IN2 L, then EN duty.
        Level(22, H),
        Duty(12, 0.5),
        // +0.25: same direction: only EN changes.
        Duty(12, 0.25),
        // -0.75: EN off first, then IN1 L, IN2 H, then EN.
        Duty(12, 0.0),
        Level(22, L),
        Level(23, H),
        Duty(12, 0.75),
        // 0: EN off, both IN low (coast, nothing left high).
        Duty(12, 0.0),
        Level(23, L),
    ]);
    let mut out = BridgeOutputs::new(script.clone(), &Config::default().joints);
    out.set_duty(0, 0.5).unwrap();
    out.set_duty(0, 0.25).unwrap();
    out.set_duty(0, -0.75).unwrap();
    out.set_duty(0, 0.0).unwrap();
    script.assert_done();
}

#[test]
fn inverted_motor_swaps_in1_and_in2() {
    use Call::*;
    let mut joints = Config::default().joints;
    joints[1].motor_inverted = true; // M2: EN 13, IN 24/25
    let script = ScriptedPins::new(&[Level(25, H), Duty(13, 0.3)]);
    let mut out = BridgeOutputs::new(script.clone(), &joints);
    out.set_duty(1, 0.3).unwrap();
    script.assert_done();
}

#[test]
fn all_off_writes_every_pin_low_even_if_cached_off() {
    use Call::*;
    // M1 EN 12 IN 22/23, M2 EN 13 IN 24/25, M3 EN 18 IN 20/21.
    let script = ScriptedPins::new(&[
        Duty(12, 0.0),
        Level(22, L),
        Level(23, L),
        Duty(13, 0.0),
        Level(24, L),
        Level(25, L),
        Duty(18, 0.0),
        Level(20, L),
        Level(21, L),
    ]);
    let mut out = BridgeOutputs::new(script.clone(), &Config::default().joints);
    out.all_off().unwrap();
    script.assert_done();
}

#[test]
fn signed_duty_maps_per_datasheet() {
    // (duty, inverted) -> (EN duty, IN1, IN2), written out by hand.
    let table = [
        (0.6, false, 0.6, H, L),
        (-0.6, false, 0.6, L, H),
        (0.6, true, 0.6, L, H),
        (-0.6, true, 0.6, H, L),
        (0.0, false, 0.0, L, L),
        (1.7, false, 1.0, H, L),
        (f64::NAN, false, 0.0, L, L),
    ];
    for (duty, inv, en, in1, in2) in table {
        let c = BridgeCommand::from_signed_duty(duty, inv);
        assert_eq!(
            (c.en_duty, c.in1, c.in2),
            (en, in1, in2),
            "duty {duty} inverted {inv}"
        );
    }
    // Brake (IN1 = IN2 with EN high) applies no drive in the sim.
    let brake = BridgeCommand {
        en_duty: 1.0,
        in1: H,
        in2: H,
    };
    assert_eq!(brake.applied_duty(false), 0.0);
    assert_eq!(
        BridgeCommand::from_signed_duty(-0.4, false).applied_duty(false),
        -0.4
    );
    assert_eq!(
        BridgeCommand::from_signed_duty(-0.4, true).applied_duty(true),
        -0.4
    );
}

#[test]
fn unknown_joint_is_an_error() {
    let script = ScriptedPins::new(&[]);
    let mut out = BridgeOutputs::new(script.clone(), &Config::default().joints);
    let err = out.set_duty(3, 0.1).unwrap_err();
    assert!(matches!(
        err,
        HardwareError::NoSuchJoint { joint: 3, count: 3 }
    ));
    script.assert_done();
}
