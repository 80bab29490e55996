//! Command-line parsing (clap) and the commands' rendering of results, errors and progress.

use clap::Parser;
use std::process::ExitCode;

/// Co-design the shape and motion of planar robot effectors by nonlinear programming.
#[derive(Debug, Parser)]
#[command(name = "effopt", version, about, long_about = None)]
pub struct Cli {}

/// Parses the arguments and runs the command; returns the process's exit status.
pub fn run() -> ExitCode {
    let _cli = Cli::parse();
    ExitCode::SUCCESS
}
