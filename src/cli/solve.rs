//! `effopt solve PROBLEM... --out DIR`: solves problem files and writes `solution.json` (and
//! figures) per problem, each as soon as it is done.
//!
//! Every file is read and validated before anything is solved: one invalid file stops the
//! batch with exit status 2 and nothing written. With one problem the outputs go to `DIR/`;
//! with several, to `DIR/<file stem>/`. A copy of the problem file is written beside its
//! solution (`problem.toml` or `problem.json`), so that `effopt export` and `effopt render`
//! find it.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use effopt::contact::{self, ContactProblem, SolveOptions};
use effopt::io::{load_problem, write_json_atomic, Problem};
use effopt::nlp::Status;

use super::observe::{show_progress, SolveObserver, StopReason};
use super::Outcome;

/// Arguments of `effopt solve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Problem files (`*.toml` or `*.json`).
    #[arg(required = true)]
    pub problems: Vec<PathBuf>,
    /// Output folder (created when missing).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Stop each solve after this many seconds (status `time_limit`, best iterate written); a
    /// grasp multi-start starts no run after it and writes the runs done (exit status 3).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub time_limit: Option<Duration>,
    /// Print Ipopt's iteration lines (on stdout).
    #[arg(long, short)]
    pub verbose: bool,
    /// No progress and no summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Grasp problems: worker processes for the multi-start (default: one per core).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Grasp problems: run only shard I of N of the seeded runs (`I/N`, 0 <= I < N) and write
    /// `shard.json` for `effopt merge`.
    #[arg(long, value_name = "I/N", value_parser = super::grasp::parse_shard)]
    pub shard: Option<effopt::grasp::multistart::ShardSpec>,
    /// Grasp problems: keep the jaws from interpenetrating (the trapezoid keep-outs of thesis
    /// Sec. 3.5.3).
    #[arg(long)]
    pub jaw_keepout: bool,
    /// Contact problems: solve first with the SDF smoothed by a soft minimum of this radius
    /// (Appendix A's ridges), then re-solve exactly from there; the result and its status are
    /// always the exact problem's.
    #[arg(long, value_name = "RADIUS", value_parser = parse_radius)]
    pub smoothed_first: Option<f64>,
    /// Write solution.json only, no figures.
    #[arg(long)]
    pub no_figures: bool,
}

fn parse_radius(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!(
            "the smoothing radius must be a positive number, got {s}"
        )),
    }
}

fn parse_seconds(s: &str) -> Result<Duration, String> {
    let v: f64 = s
        .parse()
        .map_err(|_| format!("`{s}` is not a number of seconds"))?;
    if v.is_finite() && v > 0.0 {
        Ok(Duration::from_secs_f64(v))
    } else {
        Err(format!(
            "the time limit must be a positive number of seconds, got {s}"
        ))
    }
}

/// One loaded problem and where its outputs go.
struct Job {
    path: PathBuf,
    problem: Problem,
    out: PathBuf,
}

/// Solves every problem; exit 2 when any file is invalid (nothing solved), 3 when any solve
/// ended without a solution, 1 when an output could not be written.
pub fn run(args: &Args) -> Outcome {
    let mut jobs = Vec::with_capacity(args.problems.len());
    let mut invalid = false;
    for path in &args.problems {
        match load_problem(path) {
            Ok(problem) => {
                let out = if args.problems.len() == 1 {
                    args.out.clone()
                } else {
                    args.out.join(path.file_stem().unwrap_or(path.as_os_str()))
                };
                jobs.push(Job {
                    path: path.clone(),
                    problem,
                    out,
                });
            }
            Err(e) => {
                eprintln!("error: {e}");
                invalid = true;
            }
        }
    }
    if invalid {
        return Outcome::InvalidInput;
    }
    // Folders are named by file stem: two files with one stem would overwrite each other.
    for (i, a) in jobs.iter().enumerate() {
        if let Some(b) = jobs[..i].iter().find(|b| b.out == a.out) {
            eprintln!(
                "error: {} and {} would both write to {}; rename one of them or solve them separately",
                b.path.display(),
                a.path.display(),
                a.out.display()
            );
            return Outcome::InvalidInput;
        }
    }
    if let Some(job) = jobs
        .iter()
        .find(|j| matches!(j.problem, Problem::GraspQuality(_)))
    {
        eprintln!(
            "error: {}: kind: a grasp-quality file is evaluated, not solved; run `effopt grasp-quality {}`",
            job.path.display(),
            job.path.display()
        );
        return Outcome::InvalidInput;
    }
    let mut outcome = Outcome::Success;
    for job in &jobs {
        let result = match &job.problem {
            Problem::Contact(p) => solve_contact(args, job, p),
            Problem::Grasp(p) => match prepare_output(job) {
                Ok(()) => {
                    let jobs = args.jobs.unwrap_or_else(|| {
                        std::thread::available_parallelism().map_or(1, |n| n.get())
                    });
                    let options = super::grasp::RunOptions {
                        jobs,
                        shard: args.shard,
                        quiet: args.quiet,
                        figures: !args.no_figures,
                        jaw_keepout: args.jaw_keepout,
                        time_limit: args.time_limit,
                    };
                    super::grasp::solve(&job.path, p, &job.out, &options)
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    Outcome::Error
                }
            },
            // Refused above, before anything was solved.
            Problem::GraspQuality(_) => Outcome::InvalidInput,
        };
        outcome = worst(outcome, result);
        if super::observe::interrupted() {
            break;
        }
    }
    outcome
}

/// The more serious of two outcomes.
fn worst(a: Outcome, b: Outcome) -> Outcome {
    let rank = |o: Outcome| match o {
        Outcome::Success => 0,
        Outcome::NoSolution => 1,
        Outcome::InvalidInput => 2,
        Outcome::Error => 3,
    };
    if rank(b) > rank(a) {
        b
    } else {
        a
    }
}

/// Creates the output folder and copies the problem file into it.
fn prepare_output(job: &Job) -> Result<(), String> {
    std::fs::create_dir_all(&job.out)
        .map_err(|e| format!("cannot create the output folder {}: {e}", job.out.display()))?;
    let ext = job
        .path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("toml")
        .to_ascii_lowercase();
    let copy = job.out.join(format!("problem.{ext}"));
    let text = std::fs::read(&job.path)
        .map_err(|e| format!("cannot re-read {}: {e}", job.path.display()))?;
    write_bytes_atomic(&copy, &text)
}

/// Writes bytes atomically (see [`effopt::io::write_bytes_atomic`]), the error as text.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    effopt::io::write_bytes_atomic(path, bytes).map_err(|e| e.to_string())
}

/// The solve's formulation in one line: parameterization, Hessian, rows, rounds, and why the
/// status is what it is when that is not obvious.
fn contact_detail(o: &contact::ContactOutcome) -> String {
    let mut s = format!(
        "{:?} parameterization, {} Hessian, {} variables, {} constraints ({} pair rows), {} round(s)",
        o.parameterization,
        if o.exact_hessian { "exact" } else { "limited-memory" },
        o.variables,
        o.constraints,
        o.pairs,
        o.rounds
    )
    .to_lowercase();
    if o.dropped_continuity > 0 {
        s.push_str(&format!(
            ", {} redundant continuity rows left out",
            o.dropped_continuity
        ));
    }
    if o.best_feasible {
        s.push_str(", the best feasible point evaluated reported");
    }
    if let Some(r) = &o.reason {
        s.push_str(&format!("; {r}"));
    }
    s
}

fn solve_contact(args: &Args, job: &Job, problem: &ContactProblem) -> Outcome {
    if let Err(e) = prepare_output(job) {
        eprintln!("error: {e}");
        return Outcome::Error;
    }
    let label = problem
        .name
        .clone()
        .unwrap_or_else(|| job.path.display().to_string());
    let started = Instant::now();
    let mut observer =
        SolveObserver::new(&label, started, args.time_limit, show_progress(args.quiet));
    let options = SolveOptions {
        verbose: args.verbose,
        smoothed_first: args
            .smoothed_first
            .map(|radius| effopt::geometry::composite::Smoothing::SoftMin { radius }),
        ..SolveOptions::default()
    };
    let result = contact::solve_with_costs(problem, &options, Vec::new(), Some(&mut observer));
    observer.finish();
    let (mut solution, detail) = match result {
        Ok(o) => {
            let detail = contact_detail(&o);
            (o.solution, detail)
        }
        Err(e) => {
            eprintln!("error: {}: {e}", job.path.display());
            return Outcome::Error;
        }
    };
    if solution.status == Status::Interrupted
        && observer.stop_reason() == Some(StopReason::TimeLimit)
    {
        solution.status = Status::TimeLimit;
    }
    let path = job.out.join("solution.json");
    if let Err(e) = write_json_atomic(&path, &solution) {
        eprintln!("error: {e}");
        return Outcome::Error;
    }
    let figures = if args.no_figures {
        Vec::new()
    } else {
        match super::figures::write_contact_figures(problem, &solution, &job.out) {
            Ok(f) => f,
            Err(e) => {
                eprintln!("warning: {}: no figures: {e}", job.path.display());
                Vec::new()
            }
        }
    };
    if !args.quiet {
        eprintln!(
            "{label}: {} | objective {:.6e} | {} iterations | {:.3} s | max violation {:.2e}\n  {detail}\n  wrote {}",
            solution.status,
            solution.objective,
            solution.iterations,
            solution.seconds,
            solution.max_violation,
            path.display()
        );
        for f in &figures {
            eprintln!("  wrote {}", f.display());
        }
    }
    if solution.status == Status::Solved {
        Outcome::Success
    } else {
        Outcome::NoSolution
    }
}
