//! `effopt check PROBLEM...`: reads and validates problem files, prints one line per file.

use std::path::PathBuf;

use effopt::io::{load_problem, Problem};

use super::Outcome;

/// Arguments of `effopt check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Problem files (`*.toml` or `*.json`).
    #[arg(required = true)]
    problems: Vec<PathBuf>,
}

/// Validates every file; exit 2 when any is invalid.
pub fn run(args: &Args) -> Outcome {
    let mut outcome = Outcome::Success;
    for path in &args.problems {
        match load_problem(path) {
            Ok(problem) => println!("{}: ok, {}", path.display(), describe(&problem)),
            Err(e) => {
                eprintln!("error: {e}");
                outcome = Outcome::InvalidInput;
            }
        }
    }
    outcome
}

/// A one-line summary of a validated problem.
pub fn describe(problem: &Problem) -> String {
    match problem {
        Problem::Contact(p) => format!(
            "contact problem{}: N_t = {}, N_c = {}, N_d = {}, {} obstacle(s), {} cost term(s){}",
            p.name
                .as_deref()
                .map(|n| format!(" \"{n}\""))
                .unwrap_or_default(),
            p.num_intervals(),
            p.num_contacts(),
            p.effector.dofs.count(),
            p.obstacles.len(),
            p.cost.len(),
            if p.num_contacts() > p.effector.dofs.count() {
                "; over-determined continuity (N_c > N_d): solvable only where the contacts \
                 move consistently (e.g. the effector following them rigidly); redundant rows \
                 are left out and every row is checked on the result"
            } else {
                ""
            }
        ),
        Problem::GraspQuality(p) => {
            format!("grasp-quality evaluation of {} object(s)", p.objects.len())
        }
        Problem::Grasp(p) => format!(
            "grasp design problem{}: {} object(s), {} restart(s), keep {}",
            p.name
                .as_deref()
                .map(|n| format!(" \"{n}\""))
                .unwrap_or_default(),
            p.objects.len(),
            p.restarts,
            p.keep
        ),
    }
}
