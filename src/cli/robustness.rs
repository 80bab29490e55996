//! `effopt robustness PROBLEM SOLUTION --samples N --seed S [--rank K] --out DIR`: the Monte
//! Carlo robustness of a gripper design ([`effopt::grasp::robustness`]), written as
//! `DIR/robustness.json` and `DIR/robustness.svg`. Exit 0 when written (also when stopped by a
//! signal: the report says `stopped` and covers the samples done), 2 for invalid input, 1 when
//! an output cannot be written, 3 (nothing measured) for a design whose status is not `solved`
//! or `feasible` unless `--force`: the success rate of a design that misses its own constraints
//! would describe no design the problem allows.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use effopt::grasp::robustness::{robustness, Perturbation, RobustnessSettings, Tolerances};
use effopt::grasp::solution::GraspSolution;
use effopt::io::{load_problem, load_problem_with, LoadOptions, Problem};
use effopt::nlp::Status;

use super::Outcome;

/// Arguments of `effopt robustness`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The problem file (`kind = "grasp"` or `"contact"`).
    problem: PathBuf,
    /// Its solution (`solution.json` of `effopt solve`).
    solution: PathBuf,
    /// Monte Carlo samples.
    #[arg(long, default_value_t = 1000)]
    samples: usize,
    /// Seed of the samples.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Which kept design (1 = the best).
    #[arg(long, default_value_t = 1)]
    rank: usize,
    /// Output folder (created when missing).
    #[arg(short, long)]
    out: PathBuf,
    /// Threads (default: one per core).
    #[arg(short, long)]
    jobs: Option<usize>,
    /// Object vertex noise, fraction of the object's size.
    /// Default 0.01 for a gripper, 0.002 for a contact effector (docs/robustness.md).
    #[arg(long)]
    shape: Option<f64>,
    /// Object position noise relative to the gripper, fraction of the object's size.
    /// Default 0.01 for a gripper, 0.002 for a contact effector (docs/robustness.md).
    #[arg(long)]
    position: Option<f64>,
    /// Object orientation noise relative to the gripper, radians.
    /// Default 0.01 for a gripper, 0.002 for a contact effector (docs/robustness.md).
    #[arg(long)]
    rotation: Option<f64>,
    /// Error of the opening before closing, fraction of the object's size.
    #[arg(long, default_value_t = Perturbation::default().opening)]
    opening: f64,
    /// Jaw vertex noise, fraction of the objects' size.
    #[arg(long, default_value_t = Perturbation::default().jaw_shape)]
    jaw_shape: f64,
    /// The gap that still counts as contact, fraction of the object's size.
    /// Default 0.005 for a gripper, 0.005 for a contact effector (docs/robustness.md).
    #[arg(long)]
    gap: Option<f64>,
    /// How far a contact may slide along its edge, fraction of the object's size.
    #[arg(long, default_value_t = Tolerances::default().slide)]
    slide: f64,
    /// Largest angle between contact normal and planned edge normal, radians.
    #[arg(long, default_value_t = Tolerances::default().normal)]
    normal: f64,
    /// How far behind its planned place each jaw starts closing, fraction of the object's size.
    #[arg(long, default_value_t = Tolerances::default().clearance)]
    clearance: f64,
    /// Measure even a design whose status is not `solved` or `feasible`.
    #[arg(long)]
    force: bool,
    /// The flags of [`GRASP_ONLY`] given on the command line (filled in after parsing).
    #[arg(skip)]
    pub given: Vec<String>,
}

/// Refuses a design that is not usable (exit status 3, nothing written) unless `--force`.
fn refuse_unusable(args: &Args, what: &str, status: Status) -> Result<(), Outcome> {
    if status.is_usable() || args.force {
        return Ok(());
    }
    eprintln!(
        "error: {}: {what} has status `{status}`, not `solved` or `feasible`: it does not meet the problem's constraints, so its success rate would describe no allowed design; nothing measured (--force measures it anyway)",
        args.solution.display()
    );
    Err(Outcome::NoSolution)
}

/// The arguments (ids) that apply to grippers only.
pub const GRASP_ONLY: &[&str] = &[
    "rank",
    "opening",
    "jaw_shape",
    "slide",
    "normal",
    "clearance",
];

/// Runs the command.
pub fn run(args: &Args) -> Outcome {
    // The original objects only: a design for a `[robustness]` problem holds a grasp per
    // perturbed copy too, the originals first.
    let nominal = LoadOptions {
        nominal: true,
        ..LoadOptions::default()
    };
    let problem = match load_problem_with(&args.problem, &nominal) {
        Ok(Problem::Grasp(p)) => p,
        Ok(Problem::Contact(p)) => return contact(args, &p),
        Ok(Problem::GraspQuality(_)) => {
            eprintln!(
                "error: {}: robustness needs a `kind = \"grasp\"` or `\"contact\"` problem",
                args.problem.display()
            );
            return Outcome::InvalidInput;
        }
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let solution: GraspSolution = match super::figures::read_json(&args.solution) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let Some(design) = args
        .rank
        .checked_sub(1)
        .and_then(|r| solution.solutions.get(r))
    else {
        eprintln!(
            "error: {}: no design of rank {} (it keeps {})",
            args.solution.display(),
            args.rank,
            solution.solutions.len()
        );
        return Outcome::InvalidInput;
    };
    if let Err(o) = refuse_unusable(args, &format!("design {}", args.rank), design.status) {
        return o;
    }
    let mut design = design.clone();
    let k = problem.objects.len();
    // A design made for the perturbed copies of a `[robustness]` section (its grasps of the
    // copies follow the originals').
    let mut for_copies = false;
    if design.grasps.len() > k {
        if let Ok(Problem::Grasp(expanded)) = load_problem(&args.problem) {
            if expanded.objects.len() == design.grasps.len() {
                design.grasps.truncate(k);
                for_copies = true;
            }
        }
    }
    let settings = RobustnessSettings {
        perturbation: Perturbation {
            shape: args.shape.unwrap_or(Perturbation::default().shape),
            position: args.position.unwrap_or(Perturbation::default().position),
            rotation: args.rotation.unwrap_or(Perturbation::default().rotation),
            opening: args.opening,
            jaw_shape: args.jaw_shape,
        },
        tolerances: Tolerances {
            gap: args.gap.unwrap_or(Tolerances::default().gap),
            slide: args.slide,
            normal: args.normal,
            clearance: args.clearance,
        },
        ..RobustnessSettings::default()
    };
    let threads = threads(args);
    let flag = super::observe::interrupt_flag();
    let stop: &AtomicBool = &flag;
    let report = match robustness(
        &problem,
        &design,
        &settings,
        args.samples,
        args.seed,
        threads,
        stop,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let svg = effopt::render::robustness::robustness_svg(&problem, &report);
    if let Err(o) = write_outputs(&args.out, &report, svg) {
        return o;
    }
    for (k, o) in report.objects.iter().enumerate() {
        let s = o.success;
        outln!(
            "object {k}: success {:.3} [{:.3}, {:.3}]  missed {} wrong {} unstable {} penetration {}",
            s.probability,
            s.wilson95[0],
            s.wilson95[1],
            o.failures.contact_missed,
            o.failures.wrong_contact,
            o.failures.unstable,
            o.failures.penetration
        );
    }
    let a = report.all_objects;
    outln!(
        "all objects: success {:.3} [{:.3}, {:.3}] over {} samples{}",
        a.probability,
        a.wilson95[0],
        a.wilson95[1],
        report.samples,
        if report.stopped { " (stopped)" } else { "" }
    );
    // What was measured: the noise and tolerances used, each flag's value or its default
    // (a design's own `[robustness] shape` is not a default here).
    let (p, tol) = (settings.perturbation, settings.tolerances);
    outln!(
        "  perturbed by (fractions of the object's size, angles in rad): shape {}, position {}, \
         rotation {}, opening {}, jaw shape {}; counted as held within: gap {}, slide {}, \
         normal {}, clearance {}",
        p.shape,
        p.position,
        p.rotation,
        p.opening,
        p.jaw_shape,
        tol.gap,
        tol.slide,
        tol.normal,
        tol.clearance
    );
    if for_copies
        && [p.position, p.rotation, p.opening, p.jaw_shape]
            .iter()
            .any(|&x| x > 0.0)
    {
        eprintln!(
            "note: this design was made for its `[robustness]` copies, which vary the objects' \
             shape only; the rates above also vary position, rotation, opening or jaw shape. \
             `--position 0 --rotation 0 --opening 0 --jaw-shape 0 --shape S` (S the section's \
             `shape`, default 0.01) measures the model it was made for"
        );
    }
    Outcome::Success
}

/// Threads: `--jobs`, else one per core.
fn threads(args: &Args) -> usize {
    args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

/// Writes `robustness.json` (the report) and `robustness.svg` into `out` (created when
/// missing), each atomically.
fn write_outputs(
    out: &std::path::Path,
    report: &impl serde::Serialize,
    svg: String,
) -> Result<(), Outcome> {
    let json = match serde_json::to_string_pretty(report) {
        Ok(j) => j,
        Err(e) => {
            eprintln!("error: cannot serialize the report: {e}");
            return Err(Outcome::Error);
        }
    };
    // The folder is held while the report is written (as `effopt solve` holds its own).
    let _lock = super::outdir::claim(out).map_err(|e| {
        eprintln!("error: {e}");
        Outcome::Error
    })?;
    for (name, text) in [("robustness.json", json), ("robustness.svg", svg)] {
        let path = out.join(name);
        if let Err(e) = super::solve::write_bytes_atomic(&path, (text + "\n").as_bytes()) {
            eprintln!("error: {}: cannot write: {e}", path.display());
            return Err(Outcome::Error);
        }
    }
    Ok(())
}

/// A contact-trajectory effector ([`effopt::contact::robustness`]): `--shape`, `--position`,
/// `--rotation` perturb, `--gap` is the contact tolerance.
fn contact(args: &Args, problem: &effopt::contact::problem::ContactProblem) -> Outcome {
    use effopt::contact::robustness::{robustness, ContactPerturbation};
    if let Some(flag) = args.given.first() {
        eprintln!(
            "error: {}: {flag} applies to grasp problems only, and this is a contact problem; leave it out",
            args.problem.display()
        );
        return Outcome::InvalidInput;
    }
    let solution: effopt::contact::solution::ContactSolution =
        match super::figures::read_json(&args.solution) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {e}");
                return Outcome::InvalidInput;
            }
        };
    if let Err(o) = refuse_unusable(args, "the solution", solution.status) {
        return o;
    }
    // A flag left out takes the contact effector's own default (not the gripper's).
    let d = ContactPerturbation::default();
    let p = ContactPerturbation {
        shape: args.shape.unwrap_or(d.shape),
        position: args.position.unwrap_or(d.position),
        rotation: args.rotation.unwrap_or(d.rotation),
        tolerance: args.gap.unwrap_or(d.tolerance),
    };
    let flag = super::observe::interrupt_flag();
    let report = match robustness(
        problem,
        &solution,
        &p,
        args.samples,
        args.seed,
        threads(args),
        &flag,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::InvalidInput;
        }
    };
    let svg = effopt::render::robustness::contact_robustness_svg(&report);
    if let Err(o) = write_outputs(&args.out, &report, svg) {
        return o;
    }
    let a = report.all_steps;
    outln!(
        "every step in contact: {:.3} [{:.3}, {:.3}] over {} samples{}",
        a.probability,
        a.wilson95[0],
        a.wilson95[1],
        report.samples,
        if report.stopped { " (stopped)" } else { "" }
    );
    outln!(
        "  perturbed by (fractions of the object's size, angles in rad): shape {}, position {}, \
         rotation {}; counted in contact within a gap of {}",
        p.shape,
        p.position,
        p.rotation,
        p.tolerance
    );
    Outcome::Success
}
