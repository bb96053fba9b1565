//! The command line, as clap derive types; doc comments are the help text.

use clap::{Parser, Subcommand};

use crate::commands::analyze::AnalyzeArgs;
use crate::commands::fit::FitArgs;
use crate::commands::info::InfoArgs;
use crate::commands::join::JoinArgs;
use crate::commands::recover::RecoverArgs;
use crate::commands::simulate::SimulateArgs;

/// Analyse Mini-Bot recordings against the leg's dynamic model.
///
/// `analyzer run.mcap` simulates the logged commands, compares the predicted and measured joint
/// angles and link ends, prints the errors and shows everything in the Rerun viewer.
///
/// Exit codes: 0 ok, 1 error, 2 usage, 3 finished but data was lost (a damaged or cut-off file).
#[derive(Debug, Parser)]
#[command(
    name = "analyzer",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    #[command(flatten)]
    pub analyze: AnalyzeArgs,

    /// More log output on stderr (-v: stages, -vv: details).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the leg model and print the trajectory as CSV.
    ///
    /// With no options but `--preset paper` this is the paper's case (Table IV):
    /// q0 = (0, −π, 0), zero torque, 0 to 5 s every 1 s.
    Simulate(SimulateArgs),
    /// Channels, message counts, duration, metadata and attachments of a recording, and whether it
    /// was closed cleanly.
    Info(InfoArgs),
    /// Rewrite a damaged or truncated recording as a complete file with all that could be read.
    Recover(RecoverArgs),
    /// Join the parts of a recording split with `recorder --split-secs` into one file.
    ///
    /// The parts must be given in order and all of them (`run-*.mcap`); the joined file is what
    /// an unsplit run would have written, with a `joined` record listing the parts.
    Join(JoinArgs),
    /// Fit each joint's drive and friction parameters (R, bridge drop, Coulomb and viscous
    /// friction, rotor inertia) to a recording; write them for `--params`.
    ///
    /// Reports each estimate with its standard error and lists the parameters the recording
    /// does not excite enough to identify (they keep their starting values). See docs/sysid.md.
    Fit(FitArgs),
}

/// The ids of the flattened Rerun options: if any was given, the user chose the sink.
pub const RERUN_SINK_ARGS: [&str; 4] = ["spawn", "save", "stdout", "connect"];
