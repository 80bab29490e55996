//! `effopt expand PROBLEM [--format toml|json]`: prints a problem file in the canonical form
//! (shorthands expanded: the motion shorthand as `[[steps]]`, contacts by edge or vertex as
//! `point` and `tangent`, named polygons as vertex lists).

use std::io::Write;
use std::path::PathBuf;

use effopt::io::{expand_problem, ExpandError, Format, LoadOptions};

use super::Outcome;

/// The output syntax of `effopt expand`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum OutFormat {
    /// TOML, the form of the example problems.
    Toml,
    /// Pretty-printed JSON.
    Json,
}

/// Arguments of `effopt expand`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The problem file (`*.toml` or `*.json`).
    problem: PathBuf,
    /// The syntax written on stdout.
    #[arg(long, value_enum, default_value_t = OutFormat::Toml)]
    format: OutFormat,
}

/// Loads the file and prints its canonical form on stdout; exit 2 when the file is invalid.
pub fn run(args: &Args) -> Outcome {
    let format = match args.format {
        OutFormat::Toml => Format::Toml,
        OutFormat::Json => Format::Json,
    };
    match expand_problem(&args.problem, format, &LoadOptions::default()) {
        Ok(text) => {
            let mut out = std::io::stdout().lock();
            match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
                Ok(()) => Outcome::Success,
                Err(e) => {
                    eprintln!("error: cannot write to stdout: {e}");
                    Outcome::Error
                }
            }
        }
        Err(ExpandError::Load(e)) => {
            eprintln!("error: {e}");
            Outcome::InvalidInput
        }
        Err(e) => {
            eprintln!("error: {}: {e}", args.problem.display());
            Outcome::Error
        }
    }
}
