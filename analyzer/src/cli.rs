//! The command line, as clap derive types; doc comments are the help text.

use clap::{Parser, Subcommand};

use crate::commands::simulate::SimulateArgs;

/// Analyse Mini-Bot recordings against the leg's dynamic model.
#[derive(Debug, Parser)]
#[command(name = "analyzer", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the leg model and print the trajectory as CSV.
    ///
    /// With no options but `--preset paper` this is the paper's case (Table IV):
    /// q0 = (0, −π, 0), zero torque, 0 to 5 s every 1 s.
    Simulate(SimulateArgs),
}
