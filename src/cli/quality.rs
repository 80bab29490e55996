//! `effopt grasp-quality FILE`: evaluates the grasp QP of every object (thesis Sec. 3.2) and
//! prints the contract's JSON on stdout. An object whose QP has no solution (`quality: null`)
//! is named on stderr with why: no stable grasp at its orientation, and the nearest of
//! [`SWEEP`] sampled orientations whose QP has one (or that none has) with the same contacts.

use std::path::PathBuf;

use effopt::grasp::problem::GraspQualityProblem;
use effopt::grasp::qp::{GraspQp, Preload, QpError, QpSettings};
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
/// wrench: the sampled orientation nearest its `theta`, or that none of [`SWEEP`] has, in words.
fn nearest_feasible(problem: &GraspQualityProblem, k: usize) -> Result<String, QpError> {
    let entry = &problem.objects[k];
    let preload = if problem.free_preload {
        Preload::Free
    } else {
        Preload::Fixed(problem.preload)
    };
    let mut qp = GraspQp::new(
        &entry.object,
        problem.friction,
        preload,
        problem.wrench,
        &QpSettings::default(),
    )?;
    let t: Vec<f64> = entry.object.contacts.iter().map(|c| c.t).collect();
    let tau = std::f64::consts::TAU;
    // Orientations at increasing angular distance from `theta`, both ways.
    let mut nearest = None;
    for i in 0..=SWEEP / 2 {
        let step = tau * i as f64 / SWEEP as f64;
        for theta in [entry.theta + step, entry.theta - step] {
            if nearest.is_none() && qp.solve(theta, &t).is_ok() {
                nearest = Some(theta);
            }
        }
        if nearest.is_some() {
            break;
        }
    }
    Ok(match nearest {
        Some(theta) => format!(
            "with these contacts the QP has a solution at theta = {theta:.4} rad, the nearest of \
             {SWEEP} sampled orientations ({:.4} rad away)",
            (theta - entry.theta).abs()
        ),
        None => format!(
            "with these contacts (friction {}) none of {SWEEP} sampled orientations has one: \
             move the contacts (edges facing each other) or raise the friction",
            problem.friction
        ),
    })
}
