//! `effopt check PROBLEM... [--json] [--figure OUT.svg]`: reads and validates problem files,
//! prints one line per file (with `--json`, one JSON object per file, each on its own line);
//! `--figure` draws the one problem given before any solve (`effopt::render::preview`).

use std::path::{Path, PathBuf};

use effopt::contact::determined::{continuity_determination, Determination};
use effopt::contact::ContactProblem;
use effopt::io::{LoadError, Problem};
use serde_json::{json, Value};

use super::input::{self, Syntax};
use super::Outcome;

/// Arguments of `effopt check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Problem files (`*.toml` or `*.json`); `-` reads stdin (with `--format`).
    #[arg(required = true)]
    problems: Vec<PathBuf>,
    /// The syntax of stdin (`-`), or of every file regardless of its extension.
    #[arg(long, value_enum)]
    format: Option<Syntax>,
    /// Print one JSON object per file on stdout (`valid`, `kind`, the counts; for an invalid
    /// file the error with its field, line and column).
    #[arg(long)]
    json: bool,
    /// Draw the problem (one file, contact or grasp) into this SVG file: the object with
    /// numbered vertices and edges, its motion and contacts, the obstacles; for grasp files
    /// each object with the contacts coloured by jaw.
    #[arg(long, value_name = "OUT.svg")]
    figure: Option<PathBuf>,
}

/// Validates every file; exit 2 when any is invalid.
pub fn run(args: &Args) -> Outcome {
    if let Some(e) = input::stdin_twice(&args.problems) {
        eprintln!("error: {e}");
        return Outcome::InvalidInput;
    }
    if let Some(figure) = &args.figure {
        if args.problems.len() != 1 {
            eprintln!(
                "error: --figure draws one problem; {} files were given",
                args.problems.len()
            );
            return Outcome::InvalidInput;
        }
        if input::is_stdin(figure) {
            eprintln!("error: --figure -: name an SVG file (the figure is not written to stdout)");
            return Outcome::InvalidInput;
        }
    }
    let mut outcome = Outcome::Success;
    for path in &args.problems {
        let name = input::name(path);
        let loaded = input::load(path, args.format).map(|(p, _)| p);
        if args.json {
            outln!("{}", report(&name, &loaded));
        }
        match loaded {
            Ok(problem) => {
                if !args.json {
                    outln!("{}: ok, {}", name.display(), describe(&problem));
                }
                if let Some(figure) = &args.figure {
                    outcome = write_preview(&problem, &name, figure);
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

/// Draws `problem` into the SVG file `figure`: exit 2 for a kind without a preview, 1 when
/// the file cannot be written.
fn write_preview(problem: &Problem, name: &Path, figure: &Path) -> Outcome {
    let options = effopt::render::FigureOptions::default();
    let svg = match problem {
        Problem::Contact(p) => effopt::render::contact_preview(p, &options).svg,
        Problem::Grasp(p) => effopt::render::grasp_preview(p, &options).svg,
        Problem::GraspQuality(_) => {
            eprintln!(
                "error: {}: --figure draws contact and grasp problems; a grasp-quality file has no preview",
                name.display()
            );
            return Outcome::InvalidInput;
        }
    };
    match effopt::io::write_bytes_atomic(figure, svg.as_bytes()) {
        Ok(()) => Outcome::Success,
        Err(e) => {
            eprintln!("error: --figure: {e}");
            Outcome::Error
        }
    }
}

/// What continuity says about a contact problem; `None` when it cannot be tested (a problem
/// that cannot be put in internal units is reported by `solve`).
fn determination(p: &ContactProblem) -> Option<Determination> {
    continuity_determination(p).ok()
}

/// The JSON report of one file.
fn report(path: &Path, loaded: &Result<Problem, LoadError>) -> Value {
    let file = path.display().to_string();
    match loaded {
        Ok(Problem::Contact(p)) => {
            let (n_c, n_d) = (p.num_contacts(), p.effector.dofs.count());
            let det = determination(p);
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
                // Whether continuity alone determines the motion from the fixed start, or
                // shows at which step no motion meets it (`effopt::contact::determined`).
                "motion_determined": matches!(det, Some(Determination::Determined(_))),
                "continuity_inconsistent": match &det {
                    Some(Determination::Inconsistent { step, residual }) => {
                        json!({ "step": step, "residual": residual })
                    }
                    _ => Value::Null,
                },
                "no_motion": match &det {
                    Some(Determination::NoMotion { step, chains, why }) => {
                        json!({ "step": step, "chains": chains, "reason": why })
                    }
                    _ => Value::Null,
                },
                "contact_in_obstacle": contact_in_obstacle(p).map(|c| json!({
                    "contact": c.contact,
                    "step": c.step,
                    "obstacle": c.obstacle,
                    "depth": c.depth,
                })),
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
            "contacts": grasp_contacts(p),
            "auto": auto_objects(p)
                .into_iter()
                .map(|(k, per_jaw, count)| json!({
                    "object": k,
                    "per_jaw": per_jaw,
                    "assignments": count.enumerated,
                    "reachable": count.reachable,
                }))
                .collect::<Vec<_>>(),
            "restarts": p.restarts,
            "keep": p.keep,
            "no_stable_grasp": cone_obstructions(p)
                .into_iter()
                .map(|(k, why)| json!({ "object": k, "reason": why }))
                .collect::<Vec<_>>(),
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
            "contact problem{}: N_t = {}, N_c = {}, N_d = {}, {} obstacle(s), {} cost term(s){}{}{}",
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
            },
            match determination(p) {
                Some(Determination::Determined(_)) => {
                    "; the motion is determined by continuity: from the fixed start each step's \
                     DOFs are the one root of Eq. (2.1) within the rate limits, so `solve` \
                     checks that motion exactly without iterating"
                        .to_owned()
                }
                Some(Determination::Inconsistent { step, residual }) => format!(
                    "; warning: no motion meets continuity (Eq. 2.1) at step {step} from the \
                     fixed start within the rate limits: every pose leaves a contact's residual \
                     of at least {residual:.3e}, so `solve` cannot succeed"
                ),
                Some(Determination::NoMotion { step, chains, why }) => format!(
                    "; warning: every motion that meets continuity (Eq. 2.1) from the fixed \
                     start violates Problem (2.3) ({chains} partial chains of its roots \
                     examined; the deepest reaches step {step}, where {why}, lengths in object \
                     radii), so `solve` cannot succeed"
                ),
                _ => String::new(),
            },
            contact_in_obstacle(p)
                .map(|c| format!(
                    "; warning: contact {} at step {} lies {:.3e} inside obstacle {} (world \
                     frame): the object's motion places it there, so no effector can keep Eq. \
                     (2.3d) and `solve` cannot succeed; change the motion, the contact or the \
                     obstacle",
                    c.contact, c.step, c.depth, c.obstacle
                ))
                .unwrap_or_default()
        ),
        Problem::GraspQuality(p) => {
            format!("grasp-quality evaluation of {} object(s)", p.objects.len())
        }
        Problem::Grasp(p) => {
            let auto: Vec<String> = auto_objects(p)
                .into_iter()
                .map(|(k, [n0, n1], c)| {
                    format!(
                        "object {k} auto ({n0}, {n1} per jaw): {} assignments, {} reachable",
                        c.enumerated, c.reachable
                    )
                })
                .collect();
            let blocked: String = cone_obstructions(p)
                .into_iter()
                .map(|(k, why)| format!("; warning: object {k}: {why}"))
                .collect();
            format!(
                "grasp design problem{}: {} object(s), {} contact(s), {} restart(s), keep {}{}{blocked}",
                p.name
                    .as_deref()
                    .map(|n| format!(" \"{}\"", super::terminal_safe(n)))
                    .unwrap_or_default(),
                p.objects.len(),
                grasp_contacts(p),
                p.restarts,
                p.keep,
                if auto.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; {} (the grasp QP screens the reachable ones when solving)",
                        auto.join("; ")
                    )
                }
            )
        }
    }
}

/// A contact point that the object's motion puts inside an obstacle.
struct ObstacleConflict {
    contact: usize,
    step: usize,
    obstacle: usize,
    /// The distance from the point to the obstacle's boundary, in the file's units.
    depth: f64,
}

/// The deepest contact point inside an obstacle, beyond the problem's length tolerance
/// (`tolerance * l`). Eq. (2.3d) asks `p_i^E[k]` to clear every obstacle mapped into the
/// effector frame `E[k]` among others, which is the world point `T_O[k] p_i^O` clearing the
/// obstacle in the world: a property of the file alone, whatever the effector does.
fn contact_in_obstacle(p: &effopt::ContactProblem) -> Option<ObstacleConflict> {
    use effopt::geometry::polygon::signed_distance;
    let tol = effopt::contact::scale::ContactScale::tolerance(p);
    let bounds: Vec<_> = p.obstacles.iter().map(|o| o.bounds()).collect();
    let mut worst: Option<ObstacleConflict> = None;
    for (k, step) in p.steps.iter().enumerate() {
        for (i, c) in step.contacts.iter().enumerate() {
            let w = step.pose.transform_point(&c.point_o);
            for (o, obstacle) in p.obstacles.iter().enumerate() {
                let (lo, hi) = bounds[o];
                if w.x < lo.x || w.y < lo.y || w.x > hi.x || w.y > hi.y {
                    continue;
                }
                let depth = -signed_distance(obstacle.vertices(), &w);
                if depth > tol && worst.as_ref().is_none_or(|b| depth > b.depth) {
                    worst = Some(ObstacleConflict {
                        contact: i,
                        step: k,
                        obstacle: o,
                        depth,
                    });
                }
            }
        }
    }
    worst
}

/// The hand-placed objects whose contacts' friction cones admit no stable grasp at any
/// orientation, with why (`effopt::grasp::multistart::cone_obstruction`: from the normals and
/// the friction alone, no QP): `solve` would end `infeasible` at once.
fn cone_obstructions(p: &effopt::grasp::GraspProblem) -> Vec<(usize, String)> {
    (0..p.objects.len())
        .filter(|&k| p.objects[k].auto.is_none())
        .filter_map(|k| effopt::grasp::multistart::cone_obstruction(p, k).map(|why| (k, why)))
        .collect()
}

/// The contacts of a gripper file: the hand-placed ones and the counts of auto objects.
fn grasp_contacts(p: &effopt::grasp::GraspProblem) -> usize {
    p.objects
        .iter()
        .map(|o| match o.auto {
            Some(a) => a.per_jaw[0] + a.per_jaw[1],
            None => o.object.contacts.len(),
        })
        .sum()
}

/// Per auto object: its index, contacts per jaw and its assignments before the QP screen
/// (geometry only, no QP: cheap).
fn auto_objects(
    p: &effopt::grasp::GraspProblem,
) -> Vec<(usize, [usize; 2], effopt::grasp::auto::AssignmentCount)> {
    let settings = effopt::grasp::auto::AutoSettings::default();
    p.objects
        .iter()
        .enumerate()
        .filter_map(|(k, o)| {
            let a = o.auto?;
            Some((
                k,
                a.per_jaw,
                effopt::grasp::auto::count_assignments(p, k, &settings),
            ))
        })
        .collect()
}
