//! `effopt expand PROBLEM [--format toml|json]`: prints a problem file in the canonical form
//! (shorthands expanded: the motion shorthand as `[[steps]]`, contacts by edge or vertex as
//! `point` and `tangent`, named polygons as vertex lists).

use std::io::Write;
use std::path::PathBuf;

use effopt::io::{write_problem, Format};

use super::input::{self, Syntax};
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
    /// The problem file (`*.toml` or `*.json`); `-` reads stdin.
    problem: PathBuf,
    /// The syntax written on stdout.
    #[arg(long, value_enum, default_value_t = OutFormat::Toml)]
    format: OutFormat,
    /// The syntax of the input: needed for stdin (`-`), else the file's extension decides.
    #[arg(long, value_enum)]
    input_format: Option<Syntax>,
}

/// Loads the file and prints its canonical form on stdout; exit 2 when the file is invalid.
pub fn run(args: &Args) -> Outcome {
    let format = match args.format {
        OutFormat::Toml => Format::Toml,
        OutFormat::Json => Format::Json,
    };
    let problem = match input::load(&args.problem, args.input_format) {
        Ok((p, _)) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    match write_problem(&problem, format) {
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
        Err(e) => {
            eprintln!("error: {}: {e}", input::name(&args.problem).display());
            Outcome::Error
        }
    }
}
