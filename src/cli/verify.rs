//! `effopt verify PROBLEM SOLUTION`: recomputes every constraint family from the two files with
//! the geometry kernel (not through the solver's constraint code), prints each family's worst
//! violation, and recomputes every number the solution reports (objective or cost, quality per
//! object, `max_violation`) and compares it with the written one; a usable status on a
//! violated point is a mismatch too. Every kept grasp design is checked. Exit 0 when all are
//! within the problem's tolerance and match, 3 when not, 2 when a file is invalid or the two
//! do not fit together (object, step or contact counts).

use std::path::PathBuf;

use effopt::contact::scale::ContactScale;
use effopt::contact::solution::ContactSolution;
use effopt::contact::verify::verify;
use effopt::grasp::nlp::GraspSettings;
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::recheck::recheck_design;
use effopt::grasp::solution::GraspSolution;
use effopt::io::Problem;
use serde_json::{json, Value};

use super::input::{self, Syntax};
use super::Outcome;

/// Arguments of `effopt verify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The problem file; `-` reads stdin (with `--format`).
    problem: PathBuf,
    /// The solution file written by `effopt solve` (`solution.json`).
    solution: PathBuf,
    /// The syntax of the problem read from stdin (`-`), or of the file regardless of its
    /// extension.
    #[arg(long, value_enum)]
    format: Option<Syntax>,
    /// Print one JSON object on stdout instead of the table: `passed`, the tolerance, each
    /// family's worst violation, the recomputed and written numbers and the mismatches.
    #[arg(long)]
    json: bool,
}

/// Prints `value` as one line of JSON on stdout.
fn print_json(value: &Value) {
    outln!("{value}");
}

/// The numbers of a contact solution (`max_violation`, `objective`) that its recomputation `v`
/// against `problem` does not reproduce, as `NAME X written, Y recomputed`.
pub(super) fn contact_number_mismatches(
    problem: &effopt::contact::ContactProblem,
    solution: &ContactSolution,
    v: &effopt::contact::verify::Verification,
) -> Vec<String> {
    // In the file's units (`contact::scale`): a length, `tolerance * l`, for `max_violation`,
    // and the objective's floor `tolerance * S` per contact row, `S` the objective scale (the
    // largest `w l^p`), so that a copy of the problem in other units compares alike.
    let scale = ContactScale::of(problem);
    let tol = problem.solver.tolerance * scale.length;
    let mut mismatches = Vec::new();
    // The written max_violation is the contract's (continuity, -phi, rates); the largest
    // family row also counts the consistency checks.
    let recomputed = v.max_violation();
    // A point a stop left unchecked writes `null` (not known): no claim to compare, unless its
    // status claims the check passed.
    let unchecked = !solution.checked() && !solution.status.is_usable();
    let matches =
        solution.max_violation.is_finite() && (solution.max_violation - recomputed).abs() <= tol;
    if !(unchecked || matches) {
        mismatches.push(format!(
            "max_violation {} written, {recomputed:.3e} recomputed",
            shown(solution.max_violation, 3)
        ));
    }
    let objective_tol = 1e-6 * solution.objective.abs().max(v.objective.abs())
        + problem.solver.tolerance
            * scale.objective
            * (problem.steps.len() * problem.num_contacts()) as f64;
    let objective_unknown = unchecked && solution.objective.is_nan();
    let objective_matches =
        solution.objective.is_finite() && (solution.objective - v.objective).abs() <= objective_tol;
    if !(objective_unknown || objective_matches) {
        mismatches.push(format!(
            "objective {} written, {:.9e} recomputed",
            shown(solution.objective, 9),
            v.objective
        ));
    }
    mismatches
}

/// A written number in scientific notation with `digits` decimals, or `not checked` for one
/// the file leaves unknown (`null`, NaN in memory).
pub(super) fn shown(value: f64, digits: usize) -> String {
    if value.is_nan() {
        "not checked".to_owned()
    } else {
        format!("{value:.digits$e}")
    }
}

/// Verifies the solution; see the module docs for the exit statuses.
pub fn run(args: &Args) -> Outcome {
    let problem = match input::load(&args.problem, args.format) {
        Ok((p, _)) => p,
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
            // A length: the tolerance times the characteristic length (`contact::scale`).
            let tol = ContactScale::tolerance(&problem);
            let rows = [
                ("continuity (2.1)", v.continuity),
                ("non-penetration (2.2)", v.non_penetration),
                ("obstacles (2.3d)", v.obstacles),
                ("rate limits (2.3e-f)", v.rates),
                ("fixed DOFs", v.fixed_dofs),
                ("surfaces vs poses", v.surfaces),
            ];
            let recomputed = v.max_violation();
            let mut mismatches = contact_number_mismatches(&problem, &solution, &v);
            let passed = v.passed_within(tol);
            if solution.status.is_usable() && !passed {
                mismatches.push(format!(
                    "status {} written, but a constraint family is violated",
                    solution.status
                ));
            }
            if args.json {
                let families: serde_json::Map<String, Value> = rows
                    .iter()
                    .map(|(name, value)| {
                        (
                            (*name).to_owned(),
                            json!({ "violation": value, "passed": *value <= tol }),
                        )
                    })
                    .collect();
                print_json(&json!({
                    "kind": "contact",
                    "passed": passed && mismatches.is_empty(),
                    "tolerance": tol,
                    "status": solution.status.to_string(),
                    "families": families,
                    "largest_violation": v.largest(),
                    "max_violation": { "recomputed": recomputed, "written": solution.max_violation },
                    "objective": { "recomputed": v.objective, "written": solution.objective },
                    "mismatches": mismatches,
                }));
            } else {
                for (name, value) in rows {
                    outln!(
                        "{name:<24} {value:>10.3e}  {}",
                        if value <= tol { "ok" } else { "VIOLATED" }
                    );
                }
                outln!(
                    "{:<24} {:>10.3e}  {}  (largest row; tolerance {tol:.1e})",
                    "largest violation",
                    v.largest(),
                    if passed { "ok" } else { "VIOLATED" }
                );
                outln!(
                    "{:<24} {:>10.3e}  (written {})",
                    "max_violation",
                    recomputed,
                    shown(solution.max_violation, 3)
                );
                outln!(
                    "{:<24} {:>10.3e}  (written {})",
                    "objective",
                    v.objective,
                    shown(solution.objective, 3)
                );
                for m in &mismatches {
                    outln!("MISMATCH: {m}");
                }
            }
            if passed && mismatches.is_empty() {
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
        Problem::Grasp(problem) => verify_grasp_solution(&problem, &args.solution, args.json),
    }
}

/// Verifies every kept gripper of a grasp solution ([`recheck_design`]): contact clearance
/// against the swept composites (with the NLP's sweep length), edge positions, the grasp QPs
/// re-solved, the jaw polygons against every object, and every written number (cost, quality
/// per object, `max_violation`, status, `complete`) recomputed. Exit 0 when every kept design
/// passes and matches, 3 when one does not, 2 when a design does not fit the problem's shape.
fn verify_grasp_solution(problem: &GraspProblem, path: &std::path::Path, as_json: bool) -> Outcome {
    let solution: GraspSolution = match super::figures::read_json(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    if solution.solutions.is_empty() {
        if as_json {
            print_json(&json!({
                "kind": "grasp",
                "passed": false,
                "designs": [],
                "reason": "no gripper to verify: every run failed",
            }));
        } else {
            outln!("no gripper to verify: every run failed");
        }
        return Outcome::NoSolution;
    }
    let nlp = GraspSettings::default();
    let mut all_passed = true;
    let mut designs = Vec::new();
    for (rank, s) in solution.solutions.iter().enumerate() {
        let check = match recheck_design(problem, s, &nlp) {
            Ok(c) => c,
            Err(e) => {
                eprintln!(
                    "error: {}: design {}: does not fit the problem: {e}",
                    path.display(),
                    rank + 1
                );
                return Outcome::InvalidInput;
            }
        };
        let v = &check.verification;
        let passed = check.passed();
        all_passed &= passed;
        let families = [
            ("contact clearance (3.3)", &v.contact_clearance),
            ("edge positions", &v.edge_positions),
            ("grasp feasibility (3.1)", &v.grasp_feasibility),
            ("torque robustness (3.5)", &v.torque_robustness),
            ("jaw contacts", &v.jaw_contacts),
            ("jaw penetration", &v.jaw_penetration),
            ("jaw interpenetration", &v.jaw_interpenetration),
        ];
        if as_json {
            let rows: serde_json::Map<String, Value> = families
                .iter()
                .filter_map(|(name, family)| {
                    family.as_ref().map(|f| {
                        (
                            (*name).to_owned(),
                            json!({
                                "violation": f.violation,
                                "passed": f.passed,
                                "counted": f.counted,
                            }),
                        )
                    })
                })
                .collect();
            designs.push(json!({
                "rank": rank + 1,
                "run": s.run,
                "status": s.status.to_string(),
                "complete": s.complete,
                "passed": passed,
                // The contract's `max_violation` (Eq. (3.3), in the file's length unit), as
                // the contact form writes it; the families' largest violation is internal.
                "max_violation": { "recomputed": check.max_violation, "written": s.max_violation },
                "largest_violation": v.max_violation,
                "tolerance": v.tolerance,
                "length_unit": check.length,
                "families": rows,
                "jaws": s.jaws.is_some(),
                "errors": v.errors.iter().map(|e| e.to_string()).collect::<Vec<_>>(),
                "mismatches": check.mismatches,
            }));
            continue;
        }
        outln!(
            "gripper {} (run {}, {}{}): {} (max_violation {:.3e} in the file's units; largest violation {:.3e}, tolerance {:.1e}, in units of {:.6e})",
            rank + 1,
            s.run,
            s.status,
            if s.complete { "" } else { ", incomplete" },
            if passed { "ok" } else { "VIOLATED" },
            check.max_violation,
            v.max_violation,
            v.tolerance,
            check.length
        );
        for (name, family) in families {
            if let Some(f) = family {
                outln!(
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
        if s.jaws.is_none() {
            outln!(
                "  no jaw polygons: {}",
                s.reason.as_deref().unwrap_or("none written")
            );
        }
        for e in &v.errors {
            outln!("  error: {e}");
        }
        for m in &check.mismatches {
            outln!("  MISMATCH: {m}");
        }
    }
    if as_json {
        print_json(&json!({
            "kind": "grasp",
            "passed": all_passed,
            "designs": designs,
        }));
    }
    if all_passed {
        Outcome::Success
    } else {
        Outcome::NoSolution
    }
}
