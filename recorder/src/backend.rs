//! Picks and opens a hardware backend. Runs after the config is validated:
//! this is the first place any pin is touched.

use std::fs::File;
use std::sync::Arc;

use minibot_log::PwmKind;

use crate::sim::{
    PLANT_PROTOCOL_VERSION, PlantHello, PlantProcess, SimLeg, SimOptions, SimTruth, VirtualClock,
};
use crate::{
    BridgeOutputs, Clock, Config, EncoderInput, HardwareError, JOINT_COUNT, MonotonicClock,
    MotorOutput, OffSwitch, monotonic_nanos,
};

/// `--backend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// The build's hardware: Raspberry Pi GPIO in a build with `rpi` (an error if it cannot be
    /// opened, never a silent fall back to the sim), the simulated leg in a build without it.
    Auto,
    /// The simulated leg.
    Sim,
    /// Raspberry Pi GPIO (needs the `rpi` build feature).
    Rpi,
}

/// The backend a run uses, decided from `--backend` and the build.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendKind {
    Sim,
    Rpi,
}

impl BackendKind {
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Sim => "sim",
            BackendKind::Rpi => "rpi",
        }
    }
}

/// `--backend rpi` in a build without the `rpi` feature.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "--backend rpi: this binary was built without the `rpi` cargo feature and cannot drive GPIO \
     (cross-build it with scripts/cross-pi.sh)"
)]
pub struct NoRpiFeature;

impl BackendChoice {
    /// The backend this choice means in this build, and the line that says why when `auto` chose.
    /// In the Pi build `auto` is the Pi: a Pi build that cannot open its GPIO must fail (exit 1,
    /// saying what could not be opened), not record a simulated leg while a user (or systemd)
    /// believes the robot ran.
    pub fn resolve(self) -> Result<(BackendKind, Option<&'static str>), NoRpiFeature> {
        let rpi_build = cfg!(feature = "rpi");
        match self {
            BackendChoice::Sim => Ok((BackendKind::Sim, None)),
            BackendChoice::Rpi if rpi_build => Ok((BackendKind::Rpi, None)),
            BackendChoice::Rpi => Err(NoRpiFeature),
            BackendChoice::Auto if rpi_build => Ok((BackendKind::Rpi, None)),
            BackendChoice::Auto => Ok((
                BackendKind::Sim,
                Some("backend auto: built without the `rpi` feature, using the simulated leg"),
            )),
        }
    }
}

/// Sim settings from the command line.
#[derive(Debug)]
pub struct SimSetup {
    pub options: SimOptions,
    /// Virtual clock: as fast as the CPU allows, and repeatable.
    pub virtual_clock: bool,
    /// Where the virtual clock starts, ns (None: the real CLOCK_MONOTONIC now).
    pub virtual_clock_start_nanos: Option<u64>,
    /// Test hook: one line per pin write.
    pub pin_log: Option<File>,
    /// Test hook: the encoder read blocks forever this long after the first read.
    pub stall_after_nanos: Option<u64>,
    /// `--sim-plant`: the leg's physics from this command's process ([`PlantProcess`]).
    pub plant_command: Option<String>,
}

/// An opened backend.
pub struct Backend {
    pub name: &'static str,
    pub motors: Box<dyn MotorOutput>,
    /// The same motor pins, reachable without the motor lock ([`crate::SafeMotors`]).
    pub off_switch: Arc<dyn OffSwitch>,
    pub encoders: Box<dyn EncoderInput + Send>,
    pub clock: Box<dyn Clock + Send>,
    /// The simulated leg (sim only).
    pub sim: Option<SimLeg>,
    /// How each joint's EN pin is driven.
    pub pwm_kinds: [PwmKind; JOINT_COUNT],
}

/// True when built with `rpi` and rppal recognises the machine as a Raspberry Pi.
pub fn rpi_available() -> bool {
    #[cfg(feature = "rpi")]
    {
        crate::rpi::on_raspberry_pi()
    }
    #[cfg(not(feature = "rpi"))]
    {
        false
    }
}

/// Opens the backend `kind`: the first place any pin is touched.
pub fn open_backend(
    kind: BackendKind,
    config: &Config,
    nominal_leg: dynamics::LegParams,
    sim: SimSetup,
) -> Result<Backend, HardwareError> {
    if kind == BackendKind::Rpi {
        #[cfg(feature = "rpi")]
        {
            let parts = crate::rpi::open(config)?;
            return Ok(Backend {
                name: "rpi",
                motors: parts.motors,
                off_switch: parts.off_switch,
                encoders: parts.encoders,
                clock: Box::new(MonotonicClock),
                sim: None,
                pwm_kinds: parts.pwm_kinds,
            });
        }
        #[cfg(not(feature = "rpi"))]
        {
            return Err(HardwareError::Unavailable {
                backend: "rpi",
                reason: NoRpiFeature.to_string(),
            });
        }
    }
    let truth = SimTruth::from_config(config, nominal_leg, sim.options);
    let leg = match &sim.plant_command {
        None => SimLeg::new(config, truth),
        Some(command) => {
            let hello = PlantHello {
                protocol: PLANT_PROTOCOL_VERSION,
                robot: crate::robot_record(config, &nominal_leg).to_metadata(),
                pwm_frequency_hz: config.pwm_frequency_hz,
                initial_q_rad: sim.options.initial_q_rad,
            };
            let (process, plant_truth) = PlantProcess::spawn(command, &hello)?;
            SimLeg::with_process(config, truth, process, plant_truth)
        }
    };
    let second_log = match &sim.pin_log {
        Some(f) => Some(f.try_clone().map_err(|e| HardwareError::Unavailable {
            backend: "sim",
            reason: format!("cannot duplicate the pin log's descriptor: {e}"),
        })?),
        None => None,
    };
    let off_switch: Arc<dyn OffSwitch> = Arc::new(leg.off_switch(second_log));
    let mut pins = BridgeOutputs::new(leg.pins(sim.pin_log), &config.joints);
    // Same start as the Pi: every output written low before the loop starts.
    pins.all_off()?;
    let (clock, mut encoders): (Box<dyn Clock + Send>, _) = if sim.virtual_clock {
        let jitter = if sim.options.ideal {
            0.0
        } else {
            sim.options.timing_jitter_std_nanos
        };
        let clock = VirtualClock::new(sim.options.seed, jitter, sim.virtual_clock_start_nanos);
        let encoders = leg.encoders(clock.reader());
        (Box::new(clock), encoders)
    } else {
        (
            Box::new(MonotonicClock),
            leg.encoders(Box::new(monotonic_nanos)),
        )
    };
    if let Some(after) = sim.stall_after_nanos {
        encoders.stall_after(after);
    }
    Ok(Backend {
        name: "sim",
        motors: Box::new(pins),
        off_switch,
        encoders: Box::new(encoders),
        clock,
        sim: Some(leg),
        pwm_kinds: [PwmKind::Sim; JOINT_COUNT],
    })
}
