//! Everything a recording will do, decided before anything is opened: [`RunPlan::from_args`] turns
//! the command line and the loaded config into typed values and checks them all. Pure: no pin,
//! file or clock is touched here (the caller passes the time and the command line), so every way
//! a request can be wrong is a unit test.

use std::path::PathBuf;
use std::time::Duration;

use super::args::RealtimeChoice;
use crate::protection::{CurrentGuard, ProtectionSettings, SoftLimits, StallSettings};
use crate::realtime::RealtimeRequest;
use crate::sim::SimOptions;
use crate::{
    BackendKind, Config, ConfigError, JOINT_COUNT, JointCalibration, LoopSettings, NoRpiFeature,
    PidHold, Profile, ProfileError, ProfileKind, RecordArgs, check_duty_limit, nominal_actuators,
    part_path,
};

/// Encoder resolution of the `--sim-ideal` leg, cycles per motor revolution.
pub const IDEAL_ENCODER_CYCLES_PER_REV: u32 = 1 << 30;

/// Where the virtual CLOCK_MONOTONIC starts with `--sim-start-unix-nanos`: 1 s after a pretend
/// boot (not 0, so every log_time is positive and a "0 = unset" reader cannot mistake it).
pub const SIM_FIXED_START_MONOTONIC_NANOS: u64 = 1_000_000_000;

/// How long an open-ended profile is assumed to last where it needs a length (the chirp's sweep).
const DEFAULT_SWEEP_SECS: f64 = 10.0;
/// `--amplitude` when not given, except for `sysid` (the duty limit).
const DEFAULT_AMPLITUDE: f64 = 0.2;

/// What is wrong with a request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("{option}: {source}")]
    Config {
        option: &'static str,
        source: ConfigError,
    },
    #[error("--duration {value} must be a positive number of seconds")]
    Duration { value: f64 },
    #[error(
        "--split-secs {value} must be a number of seconds no smaller than the flush interval ({flush_secs} s)"
    )]
    SplitSecs { value: f64, flush_secs: f64 },
    #[error("--sim-stall-after-secs {value} must be a non-negative number of seconds")]
    StallAfter { value: f64 },
    #[error("--sim-delay-s {value} must be a non-negative number of seconds")]
    SimDelay { value: f64 },
    #[error(transparent)]
    Profile(#[from] ProfileError),
    #[error(transparent)]
    EdgeBudget(Box<crate::encoder::EdgeBudgetError>),
    #[error(transparent)]
    Backend(#[from] NoRpiFeature),
    #[error(
        "--profile {profile} drives the motors and has no end: give --duration SECS, or \
         --until-stopped to run until a signal stops it"
    )]
    OpenEnded { profile: String },
    #[error(
        "--realtime on with --sim-fast: a virtual-clock loop never sleeps, and at SCHED_FIFO it \
         would starve the machine"
    )]
    RealtimeVirtualClock,
}

/// The simulated leg's part of the plan (used only when the backend is the sim).
#[derive(Debug, Clone, PartialEq)]
pub struct SimPlan {
    pub options: SimOptions,
    /// Virtual clock: as fast as the CPU allows, and repeatable.
    pub virtual_clock: bool,
    /// Where the virtual clock starts, ns (None: the real CLOCK_MONOTONIC now).
    pub virtual_clock_start_nanos: Option<u64>,
    /// `--sim-start-unix-nanos`: the wall-clock start, which fixes the file's times too.
    pub start_unix_nanos: Option<u64>,
    /// `--sim-initial-q` was given (an error on real hardware).
    pub initial_q_given: bool,
    /// Test hook: one line per pin write.
    pub pin_log: Option<PathBuf>,
    /// Test hook: the encoder read blocks forever this long after the first read.
    pub stall_after_nanos: Option<u64>,
    /// `--sim-plant`: the leg's physics from this command's process.
    pub plant_command: Option<String>,
}

/// Where the run's data goes.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputPlan {
    /// The file asked for (or the default name).
    pub out: PathBuf,
    /// The file written first: `out`, or its first part.
    pub first_file: PathBuf,
    pub split_interval: Option<Duration>,
    /// Writer queue: two seconds of ticks, which rides out an SD card's slow fdatasync.
    pub queue_capacity: usize,
    /// `/tf` every n-th tick.
    pub tf_every_n_ticks: u64,
    /// Serve the Foxglove WebSocket here.
    pub foxglove_bind: Option<std::net::SocketAddr>,
    /// Stream to this Rerun viewer.
    pub rerun_url: Option<String>,
}

/// A recording, decided.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// The config with the command line's overrides applied (`--rate`, `--sim-ideal`).
    pub config: Config,
    /// The config text attached to the file (the built-in default serialised when none was given).
    pub config_text: String,
    pub backend: BackendKind,
    /// What `--backend auto` chose and why (printed once), if it chose.
    pub backend_note: Option<&'static str>,
    /// The one-recorder-per-robot lock to hold for the run (always on the Pi; the sim only with
    /// `--lock`).
    pub lock: Option<PathBuf>,
    /// Real-time scheduling of the control-loop thread (`None`: normal scheduling).
    pub realtime: Option<RealtimeRequest>,
    pub profile: Profile,
    pub hold: Option<PidHold>,
    pub loop_settings: LoopSettings,
    pub sim: SimPlan,
    pub output: OutputPlan,
    pub watchdog_timeout: Duration,
    /// How long a loop that outlived the watchdog may take to come back before it counts as
    /// wedged: max(2 s, 2 flush intervals, 5 watchdog timeouts), long enough for the writer to
    /// flush what it has and for stalls of a few timeouts to end.
    pub stuck_grace: Duration,
    /// No status line.
    pub quiet: bool,
    /// What the `recorder` record stores as the command line.
    pub command_line: String,
}

impl RunPlan {
    /// Decides the run. `config` is the loaded config and its text ([`Config::load`]);
    /// `now_unix_secs` names the default output file; `command_line` is recorded in the file.
    pub fn from_args(
        args: &RecordArgs,
        config: (Config, String),
        now_unix_secs: u64,
        command_line: String,
    ) -> Result<RunPlan, PlanError> {
        let (mut config, config_text) = config;
        if args.sim_ideal {
            // "Quantisation off" for real: the ideal sim leg's encoders resolve 2^30 cycles per
            // motor turn (~3e-11 rad at the joint), and the calibration record says so, so angles
            // derived from the logged counts are exact to well below 1e-9 rad.
            for joint in &mut config.joints {
                joint.encoder_cycles_per_rev = IDEAL_ENCODER_CYCLES_PER_REV;
            }
        }
        if let Some(rate) = args.rate {
            config.loop_rate_hz = rate;
            config.validate().map_err(|source| PlanError::Config {
                option: "--rate",
                source,
            })?;
        }
        let duty_limit = match args.max_duty {
            Some(m) => {
                check_duty_limit("--max-duty", m).map_err(|source| PlanError::Config {
                    option: "--max-duty",
                    source,
                })?;
                m.min(config.duty_limit)
            }
            None => config.duty_limit,
        };
        // The encoders' worst-case edge rate against the GPIO input's budget (the ideal sim has
        // no edges: its 2^30-cycle encoders log exact angles).
        if !args.sim_ideal {
            crate::check_edge_budget(&config, duty_limit).map_err(PlanError::EdgeBudget)?;
        }
        if let Some(value) = args.duration
            && !(value.is_finite() && value > 0.0)
        {
            return Err(PlanError::Duration { value });
        }
        if let Some(value) = args.split_secs
            && !(value.is_finite() && value >= config.flush_interval_secs)
        {
            return Err(PlanError::SplitSecs {
                value,
                flush_secs: config.flush_interval_secs,
            });
        }
        if let Some(value) = args.sim_delay_s
            && !(value.is_finite() && value >= 0.0)
        {
            return Err(PlanError::SimDelay { value });
        }
        let stall_after_nanos = match args.sim_stall_after_secs {
            Some(value) if !(value.is_finite() && value >= 0.0) => {
                return Err(PlanError::StallAfter { value });
            }
            other => other.map(|s| (s * 1e9) as u64),
        };
        let kind = ProfileKind::parse(
            &args.profile,
            args.step_time,
            args.chirp_to.0,
            args.duration.unwrap_or(DEFAULT_SWEEP_SECS),
        )?;
        let amplitude = match (&args.amplitude, &kind) {
            (Some(given), _) => given.0,
            // The most the loop lets through: the back-EMF term that separates R from V_0 is
            // |d|·q̇. On ten seeds no test uses, 30 s at 0.4 identified 5–11 of the 15 drive
            // parameters, at the duty limit 10–13 (12–15 with `analyzer fit`'s 0.1 s restart
            // fit; docs/sysid.md). The soft limits still hold the leg.
            (None, ProfileKind::Sysid) => [duty_limit; JOINT_COUNT],
            (None, _) => [DEFAULT_AMPLITUDE; JOINT_COUNT],
        };
        let profile = Profile {
            kind,
            amplitude,
            frequency_hz: args.frequency.0,
        };
        if profile.drives() && args.duration.is_none() && !args.until_stopped {
            return Err(PlanError::OpenEnded {
                profile: args.profile.clone(),
            });
        }
        let (backend, backend_note) = args.backend.resolve()?;
        let lock = match backend {
            BackendKind::Rpi => Some(
                args.lock
                    .clone()
                    .unwrap_or_else(|| PathBuf::from(&config.lock_path)),
            ),
            BackendKind::Sim => args.lock.clone(),
        };
        let rt = &config.realtime;
        let wanted = match args.realtime {
            RealtimeChoice::Off => false,
            RealtimeChoice::Auto => backend == BackendKind::Rpi,
            RealtimeChoice::On => {
                if args.sim_fast {
                    return Err(PlanError::RealtimeVirtualClock);
                }
                true
            }
        };
        let realtime = (wanted && (rt.priority > 0 || rt.lock_memory || rt.cpu.is_some()))
            .then_some(RealtimeRequest {
                priority: rt.priority,
                lock_memory: rt.lock_memory,
                cpu: rt.cpu,
                required: rt.required,
            });
        let p = &config.protection;
        let protection = ProtectionSettings {
            ramp_secs: p.ramp_secs,
            soft_limits: SoftLimits {
                limits_rad: config.soft_limits_rad(),
                decel_rad_s2: p.limit_decel_rad_s2,
                brake_duty_s_per_rad: p.limit_brake_duty_s_per_rad,
                wall_duty_per_rad: p.limit_wall_duty_per_rad,
            },
            current: Some(CurrentGuard::new(
                nominal_actuators(&config),
                p.current_limit_a,
            )),
            stall: Some(StallSettings {
                duty: p.stall_duty,
                speed_rad_s: p.stall_speed_rad_s,
                secs: p.stall_secs,
            }),
        };
        let hold = args.hold.map(|target| {
            PidHold::new(
                target.0,
                config.hold.kp_duty_per_rad,
                config.hold.ki_duty_per_rad_s,
                config.hold.kd_duty_s_per_rad,
                duty_limit,
            )
        });
        let out = args.out.clone().unwrap_or_else(|| {
            PathBuf::from(&config.output_dir).join(format!("run-{now_unix_secs}.mcap"))
        });
        let split_interval = args.split_secs.map(Duration::from_secs_f64);
        let first_file = match split_interval {
            Some(_) => part_path(&out, 0),
            None => out.clone(),
        };
        let tf_every_n_ticks = if config.viz_rate_hz <= 0.0 {
            1
        } else {
            (config.loop_rate_hz / config.viz_rate_hz).round().max(1.0) as u64
        };
        let loop_settings = LoopSettings {
            period_nanos: config.loop_period_nanos(),
            max_ticks: args
                .duration
                .map(|d| (d * config.loop_rate_hz).round() as u64),
            duty_limit,
            dry_run: args.dry_run,
            calibration: std::array::from_fn(|j| JointCalibration {
                counts_per_rad: config.joints[j].counts_per_rad(),
                encoder_inverted: config.joints[j].encoder_inverted,
            }),
            window_ticks: (config.loop_rate_hz / 10.0).round().max(1.0) as u64,
            fault: args.inject_fault,
            protection,
        };
        let sim = SimPlan {
            options: SimOptions {
                seed: args.seed,
                ideal: args.sim_ideal,
                encoder_noise_std_counts: args.sim_noise_counts,
                timing_jitter_std_nanos: args.sim_jitter_us * 1000.0,
                initial_q_rad: args.sim_initial_q.map(|q| q.0).unwrap_or_default(),
                friction: args.sim_friction,
                delay_s: Some(args.sim_delay_s.unwrap_or(0.0)),
            },
            virtual_clock: args.sim_fast,
            virtual_clock_start_nanos: args
                .sim_start_unix_nanos
                .map(|_| SIM_FIXED_START_MONOTONIC_NANOS),
            start_unix_nanos: args.sim_start_unix_nanos,
            initial_q_given: args.sim_initial_q.is_some(),
            pin_log: args.sim_pin_log.clone(),
            stall_after_nanos,
            plant_command: args.sim_plant.clone(),
        };
        let output = OutputPlan {
            out,
            first_file,
            split_interval,
            queue_capacity: (2.0 * config.loop_rate_hz) as usize + 64,
            tf_every_n_ticks,
            foxglove_bind: args.live.foxglove_bind(),
            rerun_url: args.live.rerun_connect.clone(),
        };
        let stuck_grace = Duration::from_secs_f64(
            (2.0 * config.flush_interval_secs)
                .max(5.0 * config.watchdog_timeout_secs)
                .max(2.0),
        );
        Ok(RunPlan {
            watchdog_timeout: Duration::from_secs_f64(config.watchdog_timeout_secs),
            stuck_grace,
            config_text,
            backend,
            backend_note,
            lock,
            realtime,
            profile,
            hold,
            loop_settings,
            sim,
            output,
            quiet: args.quiet,
            command_line,
            config,
        })
    }

    /// Whether a viewer is asked for.
    pub fn live(&self) -> bool {
        self.output.foxglove_bind.is_some() || self.output.rerun_url.is_some()
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: RecordArgs,
    }

    fn plan(line: &[&str]) -> Result<RunPlan, PlanError> {
        let argv = std::iter::once("recorder").chain(line.iter().copied());
        let args = Cli::try_parse_from(argv).expect("parses").args;
        let config = Config::default();
        let text = config.to_toml_string();
        RunPlan::from_args(&args, (config, text), 1_700_000_000, "recorder".into())
    }

    #[test]
    fn the_defaults_record_until_stopped_into_a_timestamped_file() {
        let p = plan(&[]).unwrap();
        assert_eq!(p.output.out, PathBuf::from("./run-1700000000.mcap"));
        assert_eq!(p.output.first_file, p.output.out);
        assert_eq!(p.loop_settings.max_ticks, None);
        assert_eq!(p.loop_settings.period_nanos, 2_000_000);
        assert_eq!(p.output.tf_every_n_ticks, 20, "500 Hz loop, 25 Hz /tf");
        assert_eq!(p.output.queue_capacity, 1064);
        assert_eq!(p.loop_settings.duty_limit, 0.6);
        assert_eq!(p.stuck_grace, Duration::from_secs(2));
        assert!(!p.live());
    }

    #[test]
    fn sysid_drives_at_the_duty_limit_unless_an_amplitude_is_given() {
        let amplitude = |line: &[&str]| plan(line).unwrap().profile.amplitude;
        let sysid = ["--profile", "sysid", "--duration", "30"];
        assert_eq!(
            amplitude(&sysid),
            [0.6; 3],
            "the default config's duty limit"
        );
        assert_eq!(
            amplitude(&[&sysid[..], &["--max-duty", "0.45"]].concat()),
            [0.45; 3]
        );
        assert_eq!(
            amplitude(&[&sysid[..], &["--amplitude", "0.3,0,0.2"]].concat()),
            [0.3, 0.0, 0.2]
        );
        // Every other profile keeps the documented 0.2.
        assert_eq!(
            amplitude(&["--profile", "sine", "--duration", "1"]),
            [0.2; 3]
        );
    }

    #[test]
    fn overrides_lower_limits_and_name_parts() {
        let p = plan(&[
            "--rate",
            "1000",
            "--max-duty",
            "0.9",
            "--duration",
            "2.5",
            "--split-secs",
            "60",
            "--out",
            "x/run.mcap",
        ])
        .unwrap();
        assert_eq!(p.loop_settings.max_ticks, Some(2500));
        assert_eq!(p.loop_settings.duty_limit, 0.6, "--max-duty only lowers");
        assert_eq!(p.output.first_file, PathBuf::from("x/run-0000.mcap"));
        assert_eq!(p.output.tf_every_n_ticks, 40, "1 kHz loop, 25 Hz /tf");
        let p = plan(&["--max-duty", "0.25", "--hold", "0,0.4,-0.6"]).unwrap();
        assert_eq!(p.loop_settings.duty_limit, 0.25);
        assert!(p.hold.is_some());
    }

    #[test]
    fn sim_ideal_resolves_two_to_the_thirty_cycles() {
        let p = plan(&["--sim-ideal"]).unwrap();
        assert!(
            p.config
                .joints
                .iter()
                .all(|j| j.encoder_cycles_per_rev == 1 << 30)
        );
        assert!(p.sim.options.ideal);
    }

    #[test]
    fn a_driving_profile_needs_a_length_or_until_stopped() {
        let e = plan(&["--profile", "sine"]).unwrap_err();
        assert_eq!(
            e,
            PlanError::OpenEnded {
                profile: "sine".into()
            }
        );
        assert_eq!(
            plan(&["--profile", "sine", "--until-stopped"])
                .unwrap()
                .loop_settings
                .max_ticks,
            None
        );
        assert!(plan(&["--profile", "step", "--duration", "2"]).is_ok());
        // Nothing driven: a sensor-only run may be open-ended, so may a hold (closed loop).
        assert!(plan(&["--profile", "zero"]).is_ok());
        assert!(plan(&["--profile", "sine", "--amplitude", "0"]).is_ok());
        assert!(plan(&["--hold", "0,0.4,-0.6"]).is_ok());
    }

    #[test]
    fn an_external_plant_takes_the_place_of_the_sims_own_physics_options() {
        let p = plan(&["--sim-plant", "python3 plant.py --seed 3"]).unwrap();
        assert_eq!(
            p.sim.plant_command.as_deref(),
            Some("python3 plant.py --seed 3")
        );
        assert_eq!(plan(&[]).unwrap().sim.plant_command, None);
        for physics in [["--sim-friction", "stiction"], ["--sim-delay-s", "0.0005"]] {
            let argv = ["recorder", "--sim-plant", "p"].into_iter().chain(physics);
            let e = Cli::try_parse_from(argv).err().expect("refused");
            assert_eq!(e.kind(), clap::error::ErrorKind::ArgumentConflict);
        }
    }

    #[test]
    fn the_backend_lock_and_real_time_follow_the_build_and_the_options() {
        let p = plan(&["--backend", "sim"]).unwrap();
        assert_eq!((p.backend, p.backend_note), (BackendKind::Sim, None));
        assert_eq!(p.lock, None, "many sims run side by side");
        assert_eq!(p.realtime, None, "the sim is not real-time unless asked");
        let p = plan(&[
            "--backend",
            "sim",
            "--lock",
            "/tmp/x.lock",
            "--realtime",
            "on",
        ])
        .unwrap();
        assert_eq!(p.lock, Some(PathBuf::from("/tmp/x.lock")));
        assert_eq!(
            p.realtime,
            Some(RealtimeRequest {
                priority: 50,
                lock_memory: true,
                cpu: None,
                required: false
            })
        );
        assert_eq!(
            plan(&["--backend", "sim", "--sim-fast", "--realtime", "on"]).unwrap_err(),
            PlanError::RealtimeVirtualClock
        );
        let auto = plan(&[]);
        if cfg!(feature = "rpi") {
            // The Pi build: auto is the Pi, with the robot's lock and real-time; never the sim.
            let p = auto.unwrap();
            assert_eq!((p.backend, p.backend_note), (BackendKind::Rpi, None));
            assert_eq!(
                p.lock,
                Some(PathBuf::from("/run/lock/minibot-recorder.lock"))
            );
            assert!(p.realtime.is_some());
            assert!(plan(&["--realtime", "off"]).unwrap().realtime.is_none());
        } else {
            let p = auto.unwrap();
            assert_eq!(p.backend, BackendKind::Sim);
            assert!(
                p.backend_note
                    .unwrap()
                    .contains("without the `rpi` feature")
            );
            assert_eq!(
                plan(&["--backend", "rpi"]).unwrap_err(),
                PlanError::Backend(NoRpiFeature)
            );
        }
    }

    #[test]
    fn the_protection_comes_from_the_config() {
        let p = plan(&[]).unwrap().loop_settings.protection;
        assert_eq!(p.ramp_secs, 0.25);
        assert_eq!(
            p.soft_limits.limits_rad,
            [(-2.2, 2.2), (-2.2, 2.2), (-2.5, 2.5)]
        );
        assert_eq!(p.soft_limits.decel_rad_s2, 30.0);
        assert!(p.current.is_some());
        let stall = p.stall.unwrap();
        assert_eq!(
            (stall.duty, stall.speed_rad_s, stall.secs),
            (0.45, 0.05, 1.0)
        );
    }

    #[test]
    fn every_bad_request_is_an_error_naming_the_option() {
        let cases: [(&[&str], &str); 7] = [
            (&["--rate", "2000"], "--rate"),
            (&["--rate", "0"], "--rate"),
            (&["--max-duty", "1.5"], "--max-duty"),
            (&["--duration", "0"], "--duration"),
            (&["--duration=-1"], "--duration"),
            (&["--split-secs", "0.1"], "--split-secs"),
            (&["--profile", "wobble"], "unknown profile"),
        ];
        for (line, want) in cases {
            let e = plan(line).unwrap_err().to_string();
            assert!(e.contains(want), "{line:?}: {e}");
        }
    }
}
