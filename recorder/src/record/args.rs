//! The command line of a recording, as clap derive types; doc comments are the help text. Lists
//! (`--amplitude 0.2` or `0.1,0.2,0.3`) are parsed by clap into [`JointValues`], so nothing
//! downstream sees a string.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::str::FromStr;

use clap::Args;

use crate::{BackendChoice, InjectedFault, JOINT_COUNT};

/// One number for every joint, or one per joint: `0.2` or `0.1,0.2,0.3`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointValues(pub [f64; JOINT_COUNT]);

impl FromStr for JointValues {
    type Err = String;
    fn from_str(value: &str) -> Result<Self, String> {
        let expected = || {
            format!("expected one number or {JOINT_COUNT} comma-separated numbers, got {value:?}")
        };
        let parts: Vec<f64> = value
            .split(',')
            .map(|p| p.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| expected())?;
        if parts.iter().any(|v| !v.is_finite()) {
            return Err(expected());
        }
        match parts.len() {
            1 => Ok(JointValues([parts[0]; JOINT_COUNT])),
            JOINT_COUNT => Ok(JointValues([parts[0], parts[1], parts[2]])),
            _ => Err(expected()),
        }
    }
}

impl FromStr for InjectedFault {
    type Err = String;
    /// `loop-panic@N`, `writer-panic@N`, `thread-panic@N`, `locked-panic@N` or
    /// `stall@N:MILLIS`.
    fn from_str(text: &str) -> Result<Self, String> {
        let (kind, rest) = text
            .split_once('@')
            .ok_or_else(|| format!("{text:?}: expected KIND@TICK"))?;
        let tick = |s: &str| {
            s.parse::<u64>()
                .map_err(|_| format!("tick {s:?} is not a number"))
        };
        Ok(match kind {
            "loop-panic" => InjectedFault::LoopPanic {
                at_tick: tick(rest)?,
            },
            "writer-panic" => InjectedFault::WriterPanic {
                at_tick: tick(rest)?,
            },
            "thread-panic" => InjectedFault::ThreadPanic {
                at_tick: tick(rest)?,
            },
            "locked-panic" => InjectedFault::LockedPanic {
                at_tick: tick(rest)?,
            },
            "stall" => {
                let (t, ms) = rest
                    .split_once(':')
                    .ok_or_else(|| "expected stall@TICK:MILLIS".to_string())?;
                InjectedFault::Stall {
                    at_tick: tick(t)?,
                    millis: ms
                        .parse()
                        .map_err(|_| format!("millis {ms:?} is not a number"))?,
                }
            }
            other => return Err(format!("unknown kind {other:?}")),
        })
    }
}

/// Options of a recording (`recorder [OPTIONS]`, `recorder record [OPTIONS]`).
#[derive(Debug, Clone, Args)]
pub struct RecordArgs {
    /// TOML configuration (default: the built-in one-leg config).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output MCAP file (default: <output_dir>/run-<unix seconds>.mcap).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Duty profile: zero|step|sine|chirp|square|sysid|csv:FILE (`sysid`: multisine per joint
    /// with rests, for `analyzer fit`).
    #[arg(long, default_value = "zero")]
    pub profile: String,
    /// Duty amplitude per joint, fraction of full duty: one value or three comma-separated.
    /// Default 0.2; for `sysid` the duty limit (0.6 unless the config or --max-duty lowers it):
    /// what tells the motor's resistance from the bridge drop grows with duty × speed.
    #[arg(long)]
    pub amplitude: Option<JointValues>,
    /// Frequency per joint, Hz (sine, square, chirp start): one value or three.
    #[arg(long, default_value = "0.5")]
    pub frequency: JointValues,
    /// Chirp end frequency per joint, Hz: one value or three.
    #[arg(long, default_value = "5")]
    pub chirp_to: JointValues,
    /// Time of the step for `--profile step`, s.
    #[arg(long, default_value_t = 0.5)]
    pub step_time: f64,
    /// Run length, s. A profile that drives the motors needs it, or --until-stopped.
    #[arg(long, conflicts_with = "until_stopped")]
    pub duration: Option<f64>,
    /// Run until a signal (SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGTSTP) stops it: an open-ended
    /// run that drives the motors has to say so.
    #[arg(long)]
    pub until_stopped: bool,
    /// Split the recording into files of this many seconds of log time each: `--out run.mcap`
    /// writes run-0000.mcap, run-0001.mcap, …, each complete on its own. Keeps the writer's
    /// memory bounded on long runs (an MCAP summary indexes every chunk of its file). At least
    /// the flush interval.
    #[arg(long, value_name = "SECS")]
    pub split_secs: Option<f64>,
    /// Loop rate, Hz (overrides the config; at most 1000).
    #[arg(long)]
    pub rate: Option<f64>,
    /// Duty limit in (0, 1]; can only lower the configured `duty_limit`.
    #[arg(long)]
    pub max_duty: Option<f64>,
    /// Encoders live, outputs held off (duty 0 logged).
    #[arg(long)]
    pub dry_run: bool,
    /// Hold joint angles a,b,c (rad) with the config's PID; the profile adds on top.
    #[arg(long, value_name = "A,B,C")]
    pub hold: Option<JointValues>,
    /// Hardware backend.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    pub backend: BackendChoice,
    /// The one-recorder-per-robot lock file (default: the config's `lock_path`). The Pi backend
    /// always takes the lock; the simulated leg only when this is given.
    #[arg(long, value_name = "PATH")]
    pub lock: Option<PathBuf>,
    /// Real-time scheduling of the control-loop thread from `[realtime]`: auto = on the Pi,
    /// off on the simulated leg; on = also on the simulated leg's real clock; off = never.
    #[arg(long, value_enum, default_value_t = RealtimeChoice::Auto)]
    pub realtime: RealtimeChoice,
    /// Seed of the simulated leg's parameter draw, noise and jitter.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Simulated leg without noise, timing jitter or angle quantisation: the encoders resolve
    /// 2^30 cycles per motor turn (the calibration record says so) and the logged q_rad is the
    /// plant's exact angle.
    #[arg(long)]
    pub sim_ideal: bool,
    /// Simulated encoder noise, std in counts (before quantisation).
    #[arg(long, default_value_t = 0.0)]
    pub sim_noise_counts: f64,
    /// Simulated wake-up jitter of the virtual clock, std in µs.
    #[arg(long, default_value_t = 20.0)]
    pub sim_jitter_us: f64,
    /// Simulated leg only: its physics from an external plant process instead of `dynamics`,
    /// in the loop (the command runs under `sh -c`; the protocol is in recorder/src/sim/
    /// plant_process.rs). The pins, encoders, clock and noise are still the sim's; the file gets
    /// the plant's `plant_truth` record instead of `sim_truth`. For tests against a plant we did
    /// not write, e.g. `--sim-plant 'python3 tests/plant/plant_server.py --seed 11'`.
    #[arg(long, value_name = "COMMAND", conflicts_with_all = ["sim_friction", "sim_delay_s"])]
    pub sim_plant: Option<String>,
    /// Simulated leg only: the friction model of its joints (`coulomb_viscous`, `stribeck` or
    /// `stiction`, which holds a joint still); the drawn friction numbers are the same at each.
    /// Default coulomb_viscous, the model the analyzer starts from.
    #[arg(long, value_name = "LEVEL", default_value_t = dynamics::FrictionModel::CoulombViscous)]
    pub sim_friction: dynamics::FrictionModel,
    /// Simulated leg only: the actuation delay, s (tick k's duty reaches the motors this long
    /// after its sample time). Default 0 (none); a real leg's is a fraction of a millisecond.
    #[arg(long, value_name = "SECS")]
    pub sim_delay_s: Option<f64>,
    /// Simulated leg on a virtual clock: runs as fast as possible, repeatably.
    #[arg(long)]
    pub sim_fast: bool,
    /// Simulated leg only: start at rest at joint angles a,b,c (rad; q = 0 hangs straight down).
    /// The encoders count from q = 0, as if the leg had been homed there.
    #[arg(long, value_name = "A,B,C")]
    pub sim_initial_q: Option<JointValues>,
    /// With --sim-fast: the run starts at this wall-clock time (ns since the Unix epoch) and the
    /// virtual CLOCK_MONOTONIC at 1 s, instead of now. With the same seed and command line the
    /// file then repeats byte for byte.
    #[arg(long, requires = "sim_fast", value_name = "NANOS")]
    pub sim_start_unix_nanos: Option<u64>,
    /// No status line even on a terminal.
    #[arg(long)]
    pub quiet: bool,
    #[command(flatten)]
    pub live: LiveArgs,
    /// Test hook: append every simulated pin write to this file.
    #[arg(long, hide = true)]
    pub sim_pin_log: Option<PathBuf>,
    /// Test hook: loop-panic@N | writer-panic@N | thread-panic@N | locked-panic@N |
    /// stall@N:MILLIS.
    #[arg(long, hide = true)]
    pub inject_fault: Option<InjectedFault>,
    /// Test hook (sim): this long after the first encoder read, the read blocks forever.
    #[arg(long, hide = true)]
    pub sim_stall_after_secs: Option<f64>,
}

/// `--realtime`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RealtimeChoice {
    Auto,
    On,
    Off,
}

/// Default Foxglove WebSocket address: loopback only, Foxglove's usual port.
pub const DEFAULT_LIVE_BIND: &str = "127.0.0.1:8765";

/// The live-view options: Foxglove WebSocket and Rerun gRPC.
#[derive(Debug, Clone, Args)]
pub struct LiveArgs {
    /// Serve the recording live over the Foxglove WebSocket protocol (open Foxglove →
    /// "Open connection" → ws://127.0.0.1:8765). Viewers never slow the loop down.
    #[arg(long)]
    pub live: bool,
    /// Address for `--live` (implies it). Loopback by default; 0.0.0.0:8765 exposes the robot's
    /// data to the whole network. Port 0 picks a free port (printed at start).
    #[arg(long, value_name = "ADDR")]
    pub live_bind: Option<SocketAddr>,
    /// Stream to a Rerun viewer over gRPC, e.g. rerun+http://127.0.0.1:9876/proxy (start one
    /// with `rerun`). Desktop builds only (feature `rerun`).
    #[arg(long, value_name = "URL")]
    pub rerun_connect: Option<String>,
}

impl LiveArgs {
    /// The WebSocket address asked for, if any.
    pub fn foxglove_bind(&self) -> Option<SocketAddr> {
        match self.live_bind {
            Some(addr) => Some(addr),
            None if self.live => Some(DEFAULT_LIVE_BIND.parse().expect("valid default")),
            None => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_values_take_one_or_three_finite_numbers() {
        assert_eq!("0.2".parse(), Ok(JointValues([0.2; 3])));
        assert_eq!(" 1, -2 ,3".parse(), Ok(JointValues([1.0, -2.0, 3.0])));
        for bad in ["", "1,2", "1,2,3,4", "a", "NaN", "1,inf,2"] {
            let e = bad.parse::<JointValues>().unwrap_err();
            assert!(e.contains("comma-separated"), "{bad:?}: {e}");
        }
    }

    #[test]
    fn injected_faults_parse_as_the_tests_write_them() {
        assert_eq!(
            "stall@40:300".parse(),
            Ok(InjectedFault::Stall {
                at_tick: 40,
                millis: 300
            })
        );
        assert_eq!(
            "loop-panic@3".parse(),
            Ok(InjectedFault::LoopPanic { at_tick: 3 })
        );
        assert!("boom@3".parse::<InjectedFault>().is_err());
        assert!("stall@3".parse::<InjectedFault>().is_err());
    }
}
