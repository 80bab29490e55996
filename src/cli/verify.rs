//! `effopt verify PROBLEM SOLUTION`: recomputes every constraint family from the two files with
//! the geometry kernel (not through the solver's constraint code) and prints each family's
//! worst violation. Exit 0 when all are within the problem's tolerance, 3 when not, 2 when a
//! file is invalid or the two do not fit together.

use std::path::PathBuf;

use effopt::contact::solution::ContactSolution;
use effopt::contact::verify::verify;
use effopt::grasp::nlp::{max_diameter, GraspSettings};
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::solution::GraspSolution;
use effopt::grasp::verify::{verify_grasp_with, VerifySettings};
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
            let solution: ContactSolution = match super::figures::read_json(&args.solution) {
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
                println!(
                    "{name:<24} {value:>10.3e}  {}",
                    if value <= tol { "ok" } else { "VIOLATED" }
                );
            }
            println!(
                "{:<24} {:>10.3e}  (tolerance {tol:.1e})",
                "max_violation",
                v.max_violation()
            );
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
        Problem::Grasp(problem) => verify_grasp_solution(&problem, &args.solution),
    }
}

/// Verifies every kept gripper of a grasp solution: contact clearance against the swept
/// composites (with the NLP's sweep length), edge positions, the grasp QPs re-solved, and the
/// jaw polygons against every object. Exit 0 when the best gripper passes.
fn verify_grasp_solution(problem: &GraspProblem, path: &std::path::Path) -> Outcome {
    let solution: GraspSolution = match super::figures::read_json(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let nlp = GraspSettings::default();
    let settings = VerifySettings {
        tolerance: nlp.constraint_tolerance,
        sweep_length: Some(
            nlp.sweep_length
                .unwrap_or(nlp.sweep_factor * max_diameter(problem)),
        ),
    };
    if solution.solutions.is_empty() {
        println!("no gripper to verify: every run failed");
        return Outcome::NoSolution;
    }
    let mut best_passed = false;
    for (rank, s) in solution.solutions.iter().enumerate() {
        let grasps = s.configurations();
        let v = verify_grasp_with(problem, &grasps, s.jaws.as_ref(), &settings);
        println!(
            "gripper {}: {} (max violation {:.3e}, tolerance {:.1e})",
            rank + 1,
            if v.passed { "ok" } else { "VIOLATED" },
            v.max_violation,
            v.tolerance
        );
        let families = [
            ("contact clearance (3.3)", &v.contact_clearance),
            ("edge positions", &v.edge_positions),
            ("grasp feasibility (3.1)", &v.grasp_feasibility),
            ("torque robustness (3.5)", &v.torque_robustness),
            ("jaw contacts", &v.jaw_contacts),
            ("jaw penetration", &v.jaw_penetration),
            ("jaw interpenetration", &v.jaw_interpenetration),
        ];
        for (name, family) in families {
            if let Some(f) = family {
                println!(
                    "  {name:<26} {:>10.3e}  {}{}",
                    f.violation,
                    if f.passed { "ok" } else { "VIOLATED" },
                    if f.counted {
                        ""
                    } else {
                        " (reported, not counted)"
                    }
                );
            }
        }
        for e in &v.errors {
            println!("  error: {e}");
        }
        if rank == 0 {
            best_passed = v.passed;
        }
    }
    if best_passed {
        Outcome::Success
    } else {
        Outcome::NoSolution
    }
}
