//! `effopt check PROBLEM... [--json]`: reads and validates problem files, prints one line per
//! file (with `--json`, one JSON object per file, each on its own line).

use std::path::{Path, PathBuf};

use effopt::io::{load_problem, LoadError, Problem};
use serde_json::{json, Value};

use super::Outcome;

/// Arguments of `effopt check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Problem files (`*.toml` or `*.json`).
    #[arg(required = true)]
    problems: Vec<PathBuf>,
    /// Print one JSON object per file on stdout (`valid`, `kind`, the counts; for an invalid
    /// file the error with its field, line and column).
    #[arg(long)]
    json: bool,
}

/// Validates every file; exit 2 when any is invalid.
pub fn run(args: &Args) -> Outcome {
    let mut outcome = Outcome::Success;
    for path in &args.problems {
        let loaded = load_problem(path);
        if args.json {
            println!("{}", report(path, &loaded));
        }
        match loaded {
            Ok(problem) => {
                if !args.json {
                    println!("{}: ok, {}", path.display(), describe(&problem));
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                outcome = Outcome::InvalidInput;
            }
        }
    }
    outcome
}

/// The JSON report of one file.
fn report(path: &Path, loaded: &Result<Problem, LoadError>) -> Value {
    let file = path.display().to_string();
    match loaded {
        Ok(Problem::Contact(p)) => {
            let (n_c, n_d) = (p.num_contacts(), p.effector.dofs.count());
            json!({
                "file": file,
                "valid": true,
                "kind": "contact",
                "name": p.name,
                "intervals": p.num_intervals(),
                "steps": p.steps.len(),
                "contacts": n_c,
                "dofs": n_d,
                "obstacles": p.obstacles.len(),
                "cost_terms": p.cost.len(),
                // Thesis Sec. 2.4: N_d - N_c free variables per step; none when N_c = N_d (the
                // motion is fully determined), and more contacts than DOFs over-determine it.
                "fully_determined": n_c == n_d,
                "over_determined": n_c > n_d,
            })
        }
        Ok(Problem::GraspQuality(p)) => json!({
            "file": file,
            "valid": true,
            "kind": "grasp-quality",
            "objects": p.objects.len(),
            "contacts": p.objects.iter().map(|o| o.object.contacts.len()).sum::<usize>(),
        }),
        Ok(Problem::Grasp(p)) => json!({
            "file": file,
            "valid": true,
            "kind": "grasp",
            "name": p.name,
            "objects": p.objects.len(),
            "contacts": p.objects.iter().map(|o| o.object.contacts.len()).sum::<usize>(),
            "restarts": p.restarts,
            "keep": p.keep,
        }),
        Err(e) => json!({
            "file": file,
            "valid": false,
            "error": e.to_string(),
            "field": e.field().map(|f| f.to_string()),
            "line": e.location().map(|l| l.line),
            "column": e.location().map(|l| l.column),
        }),
    }
}

/// A one-line summary of a validated problem.
pub fn describe(problem: &Problem) -> String {
    match problem {
        Problem::Contact(p) => format!(
            "contact problem{}: N_t = {}, N_c = {}, N_d = {}, {} obstacle(s), {} cost term(s){}",
            p.name
                .as_deref()
                .map(|n| format!(" \"{}\"", super::terminal_safe(n)))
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
                .map(|n| format!(" \"{}\"", super::terminal_safe(n)))
                .unwrap_or_default(),
            p.objects.len(),
            p.restarts,
            p.keep
        ),
    }
}
