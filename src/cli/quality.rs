//! `effopt grasp-quality FILE`: evaluates the grasp QP of every object (thesis Sec. 3.2) and
//! prints the contract's JSON on stdout.

use std::path::PathBuf;

use effopt::grasp::qp::QpSettings;
use effopt::grasp::quality::evaluate;
use effopt::io::{load_problem, Problem};

use super::Outcome;

/// Arguments of `effopt grasp-quality`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A `kind = "grasp-quality"` file (`*.toml` or `*.json`).
    file: PathBuf,
    /// Pretty-print the JSON.
    #[arg(long)]
    pretty: bool,
}

/// Evaluates the file; exit 2 when it is invalid or not a grasp-quality file.
pub fn run(args: &Args) -> Outcome {
    let problem = match load_problem(&args.file) {
        Ok(Problem::GraspQuality(p)) => p,
        Ok(_) => {
            eprintln!(
                "error: {}: kind: this command evaluates `kind = \"grasp-quality\"` files; \
                 solve design problems with `effopt solve`",
                args.file.display()
            );
            return Outcome::InvalidInput;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let report = match evaluate(&problem, &QpSettings::default()) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {}: {e}", args.file.display());
            return Outcome::InvalidInput;
        }
    };
    let text = if args.pretty {
        serde_json::to_string_pretty(&report)
    } else {
        serde_json::to_string(&report)
    };
    match text {
        Ok(t) => {
            outln!("{t}");
            Outcome::Success
        }
        Err(e) => {
            eprintln!("error: cannot serialize the report: {e}");
            Outcome::Error
        }
    }
}
