//! `effopt verify PROBLEM SOLUTION`: recomputes every constraint family from the two files with
//! the geometry kernel (not through the solver's constraint code) and prints each family's
//! worst violation. Exit 0 when all are within the problem's tolerance, 3 when not, 2 when a
//! file is invalid or the two do not fit together.

use std::path::PathBuf;

use effopt::contact::solution::ContactSolution;
use effopt::contact::verify::verify;
use effopt::io::{load_problem, Problem};

use super::Outcome;

/// Arguments of `effopt verify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The problem file.
    problem: PathBuf,
    /// The solution file written by `effopt solve` (`solution.json`).
    solution: PathBuf,
}

/// Reads a solution file as `T`, or says why it cannot.
fn read_solution<T: serde::de::DeserializeOwned>(path: &PathBuf) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| {
        format!("{}:{}:{}: not a solution of this problem's kind: {e}", path.display(), e.line(), e.column())
    })
}

/// Verifies the solution; see the module docs for the exit statuses.
pub fn run(args: &Args) -> Outcome {
    let problem = match load_problem(&args.problem) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    match problem {
        Problem::Contact(problem) => {
            let solution: ContactSolution = match read_solution(&args.solution) {
                Ok(s) => s,
                Err(e) => {
                    eprintln!("error: {e}");
                    return Outcome::InvalidInput;
                }
            };
            let v = match verify(&problem, &solution) {
                Ok(v) => v,
                Err(e) => {
                    eprintln!("error: {}: {e}", args.solution.display());
                    return Outcome::InvalidInput;
                }
            };
            let tol = problem.solver.tolerance;
            let rows = [
                ("continuity (2.1)", v.continuity),
                ("non-penetration (2.2)", v.non_penetration),
                ("obstacles (2.3d)", v.obstacles),
                ("rate limits (2.3e-f)", v.rates),
                ("fixed DOFs", v.fixed_dofs),
                ("surfaces vs poses", v.surfaces),
            ];
            for (name, value) in rows {
                println!("{name:<24} {value:>10.3e}  {}", if value <= tol { "ok" } else { "VIOLATED" });
            }
            println!("{:<24} {:>10.3e}  (tolerance {tol:.1e})", "max_violation", v.max_violation());
            if v.passed(tol) {
                Outcome::Success
            } else {
                Outcome::NoSolution
            }
        }
        Problem::GraspQuality(_) => {
            eprintln!(
                "error: {}: kind: grasp-quality files have no solution to verify; run `effopt grasp-quality`",
                args.problem.display()
            );
            Outcome::InvalidInput
        }
        Problem::Grasp(_) => {
            eprintln!("error: {}: grasp solutions are verified once the grasp module lands", args.problem.display());
            Outcome::InvalidInput
        }
    }
}
