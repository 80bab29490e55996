//! `effopt grasp-quality FILE`: evaluates the grasp QP of every object (thesis Sec. 3.2) and
//! prints the contract's JSON on stdout. An object whose QP has no solution (`quality: null`)
//! is named on stderr with why: no stable grasp at its orientation, and the nearest of
//! [`SWEEP`] sampled orientations whose QP has one (or that none has) with the same contacts.

use std::path::PathBuf;

use effopt::grasp::problem::GraspQualityProblem;
use effopt::grasp::qp::{QpError, QpSettings};
use effopt::grasp::quality::{evaluate, nearest_feasible_theta};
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
    for (k, o) in report.objects.iter().enumerate() {
        if let Some(failure) = &o.failure {
            let entry = &problem.objects[k];
            eprintln!(
                "note: {}: object {k} (theta = {}): quality null: no stable grasp: {failure}; {}",
                args.file.display(),
                entry.theta,
                nearest_feasible(&problem, k).unwrap_or_else(|e| e.to_string())
            );
        }
    }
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

/// The orientations sampled over a full turn by [`nearest_feasible`].
const SWEEP: usize = 720;

/// Where object `k`'s grasp QP has a solution with the same contacts (`t`), preload and
/// wrench: the sampled orientation nearest its `theta`
/// ([`effopt::grasp::quality::nearest_feasible_theta`]), or that none of [`SWEEP`] has, in words.
fn nearest_feasible(problem: &GraspQualityProblem, k: usize) -> Result<String, QpError> {
    let theta_k = problem.objects[k].theta;
    Ok(
        match nearest_feasible_theta(problem, k, SWEEP, &QpSettings::default())? {
            Some(theta) => format!(
                "with these contacts the QP has a solution at theta = {theta:.4} rad, the nearest \
                 of {SWEEP} sampled orientations ({:.4} rad away)",
                (theta - theta_k).abs()
            ),
            None => format!(
                "with these contacts (friction {}) none of {SWEEP} sampled orientations has one: \
                 move the contacts (edges facing each other) or raise the friction",
                problem.friction
            ),
        },
    )
}
