//! The simulated leg behind the hardware seam: pins in, encoder counts out.
//!
//! The plant is integrated lazily at each encoder read, from the previous
//! read to now, with the duty the pins applied held over the interval
//! (one RK4 step per tick) — exactly what the analyzer replays from the log. The
//! truth's actuation delay δ: the duty written after a read reaches the motors δ
//! later, the one before acting until then; the step blends the two drives' torques
//! by the time each acts (`dynamics::Plant::derivative_blended`, as the replay does).
//! The leg has hard stops at its mechanical range ([`HardStops`]); a step that touches
//! one is sub-stepped, and such ticks do not replay (the analyzer's model has no stops).
//!
//! The encoders go through the Pi's event path: each read synthesises the
//! kernel's edge events for the motion since the previous read (positions
//! linear in time in between, [`EdgeSynth`]) and decodes them with the same
//! [`EventStream`] and [`Sampler`], so every sim recording exercises it; at x4
//! the counts are the ideal encoder's ⌊q·counts_per_rad⌋, as before. The ideal
//! sim (2^30 cycles per motor turn) skips the edges: it logs exact angles.
//!
//! With `--sim-plant` the angles at each read come from an external process instead
//! ([`PlantProcess`]: the MuJoCo leg of tests/plant in the loop); everything after them (noise,
//! edges, decoding, sample times) is the same.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use dynamics::{Encoder, LegState, Plant, SpatialLeg, Vector3};

use super::hard_stops::HardStops;
use super::plant_process::PlantProcess;
use super::prng::Prng;
use super::truth::SimTruth;
use crate::encoder::{EdgeEvent, EdgeSynth, EventStream, QuadDecoder, Sampler, levels_at};
use crate::{
    BridgeCommand, Clock, Config, EncoderDecoding, EncoderInput, EncoderSample, HardwareError,
    JOINT_COUNT, JointConfig, Level, OffSwitch, PinSink, monotonic_nanos,
};

/// State shared by the sim's pins and encoders.
struct SimState {
    plant: Plant<SpatialLeg>,
    stops: HardStops,
    state: LegState,
    bridges: [BridgeCommand; JOINT_COUNT],
    last_sample_nanos: Option<u64>,
    max_step_nanos: u64,
    /// The truth's actuation delay, ns.
    delay_nanos: u64,
    /// The duty acting on the motors until the one written last arrives.
    acting_duty: Vector3<f64>,
    /// `--sim-plant`: the physics comes from this process instead of `plant` (which, with its
    /// stops and delay, is then unused); `state.q_rad` is its last answer, `state.qd_rad_s`
    /// stays 0 (the protocol carries angles only).
    process: Option<PlantProcess>,
}

impl SimState {
    /// Integrates `span_nanos` in equal RK4 steps of at most `max_step_nanos`, with `before`
    /// acting for the first `switch_nanos` and `after` from then on (blended within the step
    /// that holds the switch).
    fn integrate(
        &mut self,
        before: Vector3<f64>,
        after: Vector3<f64>,
        switch_nanos: u64,
        span_nanos: u64,
    ) -> Result<(), HardwareError> {
        let steps = span_nanos.div_ceil(self.max_step_nanos).max(1);
        let h = span_nanos as f64 * 1e-9 / steps as f64;
        let switch_secs = switch_nanos as f64 * 1e-9;
        for i in 0..steps {
            let start = i as f64 * h;
            // The fraction of this step `before` acts: 1 before the switch, 0 after it.
            let w = ((switch_secs - start) / h).clamp(0.0, 1.0);
            let duties: &[(Vector3<f64>, f64)] = if w == 0.0 {
                &[(after, 1.0)]
            } else if w == 1.0 {
                &[(before, 1.0)]
            } else {
                &[(before, w), (after, 1.0 - w)]
            };
            self.state = self.stops.step(&self.plant, &self.state, duties, h)?;
        }
        Ok(())
    }
}

/// Which bridge input a pin is.
#[derive(Clone, Copy)]
enum Role {
    En,
    In1,
    In2,
}

/// Handle on the simulated leg; hands out the backend parts.
#[derive(Clone)]
pub struct SimLeg {
    shared: Arc<Mutex<SimState>>,
    joints: Vec<JointConfig>,
    truth: SimTruth,
    /// The external plant's `plant_truth` record, when its physics is a process's.
    plant_truth: Option<BTreeMap<String, String>>,
}

impl SimLeg {
    pub fn new(config: &Config, truth: SimTruth) -> SimLeg {
        let plant = Plant::with_actuators(SpatialLeg::new(truth.leg), truth.actuators);
        let q0 = truth.initial_q_rad;
        // Beyond 4 nominal periods (a stall) the interval is sub-stepped so RK4 stays stable,
        // and to the step stiction asks for (T_s/4, as the analyzer's replay does).
        let stall_step_nanos = 4 * config.loop_period_nanos();
        let max_step_nanos = plant.substep_secs().map_or(stall_step_nanos, |(_, h)| {
            stall_step_nanos.min((h * 1e9) as u64)
        });
        SimLeg {
            shared: Arc::new(Mutex::new(SimState {
                stops: HardStops::new(&plant),
                plant,
                state: LegState::new(Vector3::new(q0[0], q0[1], q0[2]), Vector3::zeros()),
                bridges: [BridgeCommand::OFF; JOINT_COUNT],
                last_sample_nanos: None,
                max_step_nanos,
                delay_nanos: (truth.delay_s * 1e9).round() as u64,
                acting_duty: Vector3::zeros(),
                process: None,
            })),
            joints: config.joints.clone(),
            truth,
            plant_truth: None,
        }
    }

    /// The same leg (pins, encoders, clock, noise) with its physics from `process`, whose
    /// `plant_truth` record is `plant_truth`: the recorder's own plant, stops and delay are
    /// not used. The encoders are this sim's, so the record's `encoder_noise_std_counts` is
    /// this sim's noise, whatever the plant said.
    pub fn with_process(
        config: &Config,
        truth: SimTruth,
        process: PlantProcess,
        mut plant_truth: BTreeMap<String, String>,
    ) -> SimLeg {
        plant_truth.insert(
            minibot_log::KEY_ENCODER_NOISE_STD_COUNTS.to_owned(),
            truth.options.encoder_noise_std_counts.to_string(),
        );
        let leg = SimLeg::new(config, truth);
        leg.shared.lock().unwrap_or_else(|p| p.into_inner()).process = Some(process);
        SimLeg {
            plant_truth: Some(plant_truth),
            ..leg
        }
    }

    /// Our plant's truth (its options hold the sim's seed, noise and start pose in either case).
    pub fn truth(&self) -> &SimTruth {
        &self.truth
    }

    /// The external plant's truth record, when the physics is a process's (`--sim-plant`).
    pub fn plant_truth(&self) -> Option<&BTreeMap<String, String>> {
        self.plant_truth.as_ref()
    }

    /// The pin sink; `pin_log` (tests) receives one line per pin write.
    pub fn pins(&self, pin_log: Option<File>) -> SimPins {
        let mut roles = Vec::new();
        for (j, jc) in self.joints.iter().enumerate() {
            roles.push((jc.en_pin, j, Role::En));
            roles.push((jc.in1_pin, j, Role::In1));
            roles.push((jc.in2_pin, j, Role::In2));
        }
        SimPins {
            shared: self.shared.clone(),
            roles,
            pin_log,
        }
    }

    /// The off switch of the same pins; `pin_log` is a second descriptor of the pins' log.
    pub fn off_switch(&self, pin_log: Option<File>) -> SimOffSwitch {
        SimOffSwitch {
            shared: self.shared.clone(),
            channels: self
                .joints
                .iter()
                .enumerate()
                .map(|(j, jc)| (j, jc.en_pin, jc.in1_pin, jc.in2_pin))
                .collect(),
            pin_log,
        }
    }

    /// The encoders, reading the time from `now`.
    pub fn encoders(&self, now: Box<dyn Fn() -> u64 + Send>) -> SimEncoders {
        let lines = std::array::from_fn(|j| {
            let jc = &self.joints[j];
            [u32::from(jc.encoder_a_pin), u32::from(jc.encoder_b_pin)]
        });
        SimEncoders {
            shared: self.shared.clone(),
            now,
            encoders: std::array::from_fn(|j| Encoder {
                cycles_per_motor_rev: f64::from(self.joints[j].encoder_cycles_per_rev),
                gear_ratio: self.joints[j].gear_ratio,
                inverted: self.joints[j].encoder_inverted,
            }),
            motor_inverted: std::array::from_fn(|j| self.joints[j].motor_inverted),
            decoding: std::array::from_fn(|j| self.joints[j].encoder_decoding),
            synth: EdgeSynth::new(lines),
            lines,
            stream: None,
            sampler: Sampler::default(),
            events: Vec::with_capacity(crate::encoder::RESERVED_EDGES),
            rng: Prng::new(self.truth.options.seed ^ 0x5EED_E7C0),
            noise_std_counts: if self.truth.options.ideal {
                0.0
            } else {
                self.truth.options.encoder_noise_std_counts
            },
            ideal: self.truth.options.ideal,
            stall: None,
        }
    }

    /// The true state now (tests).
    pub fn true_state(&self) -> LegState {
        self.shared.lock().unwrap_or_else(|p| p.into_inner()).state
    }

    /// What each bridge's pins currently say (tests check the last write is off).
    pub fn bridges(&self) -> [BridgeCommand; JOINT_COUNT] {
        self.shared
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .bridges
    }
}

/// [`PinSink`] of the simulated leg.
pub struct SimPins {
    shared: Arc<Mutex<SimState>>,
    roles: Vec<(u8, usize, Role)>,
    pin_log: Option<File>,
}

impl SimPins {
    fn role(&self, pin: u8) -> Result<(usize, Role), HardwareError> {
        self.roles
            .iter()
            .find(|(p, _, _)| *p == pin)
            .map(|(_, j, r)| (*j, *r))
            // `_else`: the error's String is made only on an error, not on every pin write.
            .ok_or_else(|| HardwareError::Pin {
                pin,
                message: "not a motor pin of this leg".into(),
            })
    }

    fn log(&mut self, line: std::fmt::Arguments<'_>) {
        write_pin_log_line(self.pin_log.as_ref(), line);
    }
}

/// Appends one line to the pin log in ONE write(2): unbuffered on purpose (the last line must
/// survive a crash), and whole, because the off switch appends to the same file through its own
/// descriptor (O_APPEND makes each write land whole at the end).
fn write_pin_log_line(file: Option<&File>, line: std::fmt::Arguments<'_>) {
    let Some(mut f) = file else {
        return;
    };
    let mut buf = [0u8; 64];
    let mut cursor = std::io::Cursor::new(&mut buf[..]);
    if writeln!(cursor, "{line}").is_ok() {
        let n = cursor.position() as usize;
        let _ = f.write_all(&buf[..n]);
    }
}

/// [`OffSwitch`] of the simulated leg: writes the bridges' state and the pin log without the
/// motor lock (see [`crate::SafeMotors`]).
pub struct SimOffSwitch {
    shared: Arc<Mutex<SimState>>,
    /// (joint, EN, IN1, IN2) per joint.
    channels: Vec<(usize, u8, u8, u8)>,
    pin_log: Option<File>,
}

impl OffSwitch for SimOffSwitch {
    fn all_off(&self) -> Result<(), HardwareError> {
        let mut first_error = None;
        'joints: for &(j, en, in1, in2) in &self.channels {
            // As the Pi's off switch: the panicking thread may hold the state's lock itself.
            let deadline = std::time::Instant::now() + std::time::Duration::from_millis(50);
            loop {
                match self.shared.try_lock() {
                    Ok(mut s) => break s.bridges[j] = BridgeCommand::OFF,
                    Err(std::sync::TryLockError::Poisoned(p)) => {
                        break p.into_inner().bridges[j] = BridgeCommand::OFF;
                    }
                    Err(std::sync::TryLockError::WouldBlock)
                        if std::time::Instant::now() < deadline =>
                    {
                        std::thread::yield_now();
                    }
                    Err(std::sync::TryLockError::WouldBlock) => {
                        first_error.get_or_insert(HardwareError::Pin {
                            pin: en,
                            message: "sim state held for 50 ms; not switched off".into(),
                        });
                        continue 'joints;
                    }
                }
            }
            write_pin_log_line(self.pin_log.as_ref(), format_args!("duty {en} 0"));
            write_pin_log_line(self.pin_log.as_ref(), format_args!("level {in1} 0"));
            write_pin_log_line(self.pin_log.as_ref(), format_args!("level {in2} 0"));
        }
        first_error.map_or(Ok(()), Err)
    }
}

impl PinSink for SimPins {
    fn set_level(&mut self, pin: u8, level: Level) -> Result<(), HardwareError> {
        let (j, role) = self.role(pin)?;
        {
            let mut s = self.shared.lock().unwrap_or_else(|p| p.into_inner());
            match role {
                Role::In1 => s.bridges[j].in1 = level,
                Role::In2 => s.bridges[j].in2 = level,
                Role::En => {
                    return Err(HardwareError::Pin {
                        pin,
                        message: "EN pin takes a duty, not a level".into(),
                    });
                }
            }
        }
        self.log(format_args!("level {pin} {}", u8::from(level)));
        Ok(())
    }

    fn set_duty(&mut self, pin: u8, duty: f64) -> Result<(), HardwareError> {
        let (j, role) = self.role(pin)?;
        if !matches!(role, Role::En) || !(0.0..=1.0).contains(&duty) {
            return Err(HardwareError::Pwm {
                pin,
                message: format!("duty {duty} on a non-EN pin or outside [0, 1]"),
            });
        }
        self.shared
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .bridges[j]
            .en_duty = duty;
        self.log(format_args!("duty {pin} {duty}"));
        Ok(())
    }
}

/// [`EncoderInput`] of the simulated leg.
pub struct SimEncoders {
    shared: Arc<Mutex<SimState>>,
    now: Box<dyn Fn() -> u64 + Send>,
    /// The ideal encoders (x4 positions: `Encoder::counts_per_rad` is ×4).
    encoders: [Encoder; JOINT_COUNT],
    motor_inverted: [bool; JOINT_COUNT],
    decoding: [EncoderDecoding; JOINT_COUNT],
    synth: EdgeSynth,
    lines: crate::encoder::EncoderLines,
    /// Created at the first read, from the levels there.
    stream: Option<EventStream>,
    sampler: Sampler,
    /// One read's edges (reused).
    events: Vec<EdgeEvent>,
    rng: Prng,
    noise_std_counts: f64,
    ideal: bool,
    /// Test hook: (after how long, first read time): from then on every read blocks forever.
    stall: Option<(u64, Option<u64>)>,
}

impl SimEncoders {
    /// Test hook (`--sim-stall-after-secs`): `after_nanos` after the first read, the encoder read
    /// blocks for good, as a wedged driver or bus would: the watchdog's path.
    pub fn stall_after(&mut self, after_nanos: u64) {
        self.stall = Some((after_nanos, None));
    }
}

impl EncoderInput for SimEncoders {
    fn read_all(&mut self) -> Result<[EncoderSample; JOINT_COUNT], HardwareError> {
        let t = (self.now)();
        if let Some((after, first)) = &mut self.stall {
            let first = *first.get_or_insert(t);
            if t.saturating_sub(first) >= *after {
                loop {
                    std::thread::park();
                }
            }
        }
        let mut guard = self.shared.lock().unwrap_or_else(|p| p.into_inner());
        let s = &mut *guard;
        // The duty the bridges held since the last read (zero before the first).
        let duty = Vector3::from_fn(|j, _| s.bridges[j].applied_duty(self.motor_inverted[j]));
        if let Some(process) = s.process.as_mut() {
            s.state.q_rad = process.step(t, &duty)?;
        } else if let Some(t0) = s.last_sample_nanos {
            let dt_nanos = t.saturating_sub(t0);
            if dt_nanos > 0 {
                // The duty written after the last read arrives δ into the interval (or, in an
                // interval shorter than δ, acts from the next one).
                let arrival = s.delay_nanos.min(dt_nanos);
                let acting = s.acting_duty;
                s.integrate(acting, duty, arrival, dt_nanos)?;
                s.acting_duty = duty;
            }
        }
        s.last_sample_nanos = Some(t);
        let q = s.state.q_rad;
        drop(guard);
        // ×4 positions (noise before quantisation, as an encoder's edge jitter).
        let positions: [f64; JOINT_COUNT] = std::array::from_fn(|j| {
            let noise_rad = if self.noise_std_counts > 0.0 {
                self.rng.gaussian() * self.noise_std_counts * self.encoders[j].resolution_rad()
            } else {
                0.0
            };
            (q[j] + noise_rad) * self.encoders[j].counts_per_rad()
        });
        if self.ideal {
            return Ok(std::array::from_fn(|j| EncoderSample {
                raw_counts: self.decoding[j].counts_at(positions[j]),
                sample_time_nanos: t,
                read_time_nanos: t,
                exact_angle_rad: Some(q[j]),
                ..EncoderSample::default()
            }));
        }
        if let Some(stream) = self.stream.as_mut() {
            self.events.clear();
            self.synth.advance(positions, t, &mut self.events);
            stream
                .apply_batch(&mut self.events)
                .map_err(|e| HardwareError::EncoderThread(e.to_string()))?;
        } else {
            // The first read: the levels there, counted from q = 0 (homed there).
            let decoders = std::array::from_fn(|j| {
                let (a, b) = levels_at(positions[j]);
                let counts = self.decoding[j].counts_at(positions[j]);
                QuadDecoder::new(self.decoding[j], a, b, counts)
            });
            self.stream = Some(EventStream::new(self.lines, decoders, t));
            self.synth.advance(positions, t, &mut self.events);
        }
        let stream = self.stream.as_ref().expect("created above");
        Ok(self.sampler.sample(stream, t))
    }
}

/// A virtual CLOCK_MONOTONIC for fast, repeatable sim runs: sleeping jumps
/// straight to the deadline plus a seeded random wake-up delay.
pub struct VirtualClock {
    now: Arc<AtomicU64>,
    rng: Prng,
    jitter_std_nanos: f64,
}

impl VirtualClock {
    /// Starts at `start_nanos`, or at the real CLOCK_MONOTONIC (so log times look like a real
    /// run's) when it is `None`.
    pub fn new(seed: u64, jitter_std_nanos: f64, start_nanos: Option<u64>) -> VirtualClock {
        VirtualClock {
            now: Arc::new(AtomicU64::new(start_nanos.unwrap_or_else(monotonic_nanos))),
            rng: Prng::new(seed ^ 0xC10C),
            jitter_std_nanos,
        }
    }

    /// A reader of this clock's time (for the encoders).
    pub fn reader(&self) -> Box<dyn Fn() -> u64 + Send> {
        let now = self.now.clone();
        Box::new(move || now.load(Ordering::Acquire))
    }
}

impl Clock for VirtualClock {
    fn now_nanos(&self) -> u64 {
        self.now.load(Ordering::Acquire)
    }

    fn sleep_until_nanos(&mut self, deadline_nanos: u64) {
        // Wake-up delay: half-normal, never early (like a real scheduler).
        let delay = (self.rng.gaussian() * self.jitter_std_nanos).abs() as u64;
        let target = deadline_nanos + delay;
        if target > self.now_nanos() {
            self.now.store(target, Ordering::Release);
        }
    }
}
