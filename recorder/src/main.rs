//! `recorder`: drive a Mini-Bot leg and log it to MCAP.

mod commands;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = commands::Cli::parse();
    match commands::run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The one place an error is printed; `{:#}` shows the context chain.
            eprintln!("recorder: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
