//! `effopt solve PROBLEM... --out DIR`: solves problem files and writes `solution.json` (and
//! figures) per problem, each as soon as it is done.
//!
//! Every file is read and validated before anything is solved: one invalid file stops the
//! batch with exit status 2 and nothing written. With one problem the outputs go to `DIR/`;
//! with several, to `DIR/<file stem>/`. Every output folder is locked before anything is
//! solved (a folder another effopt is writing refuses the batch, exit status 1) and an earlier
//! problem's outputs are removed from it before the new ones are written (`super::outdir`).
//! A copy of the problem file, from the bytes read once (a FIFO is not opened twice), is
//! written beside its solution (`problem.toml` or `problem.json`), so that `effopt export`
//! and `effopt render` find it; grasp workers read that copy.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use effopt::contact::{self, ContactProblem, SolveOptions};
use effopt::io::{write_json_atomic, Format, Problem};
use effopt::nlp::Status;
use serde_json::{json, Value};

use super::input::{self, Syntax};
use super::observe::{show_progress, SolveObserver, StopReason};
use super::outdir::{self, OutputLock};
use super::{terminal_safe, Outcome};

/// Arguments of `effopt solve`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Problem files (`*.toml` or `*.json`); `-` reads stdin (with `--format`).
    #[arg(required = true)]
    pub problems: Vec<PathBuf>,
    /// The syntax of stdin (`-`), or of every file regardless of its extension.
    #[arg(long, value_enum)]
    pub format: Option<Syntax>,
    /// Output folder (created when missing). Not `-`: a solve writes a folder of files; use
    /// `--json` for the summary on stdout.
    #[arg(long, short)]
    pub out: PathBuf,
    /// Print the summary as one JSON object on stdout (`problems`: per problem its file,
    /// kind, status, numbers and the files written) instead of the lines on stderr.
    #[arg(long)]
    pub json: bool,
    /// Stop each solve after this many seconds (status `time_limit`, best iterate written); a
    /// grasp multi-start starts no run after it and writes the runs done (exit status 3).
    #[arg(long, value_name = "SECONDS", value_parser = parse_seconds)]
    pub time_limit: Option<Duration>,
    /// Print Ipopt's banner and iteration lines of contact solves (on stderr: stdout keeps
    /// only the `--json` summary).
    #[arg(long, short)]
    pub verbose: bool,
    /// No progress and no summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Grasp problems: worker processes for the multi-start (default: one per core).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Grasp problems: run only shard I of N of the seeded runs (`I/N`, 0 <= I < N) and write
    /// `shard.json` for `effopt merge`; `auto` reads I and N from a Slurm array task or a
    /// Kubernetes Indexed Job (`auto/N` or `EFFOPT_SHARD_COUNT=N` gives the count).
    #[arg(long, value_name = "I/N|auto", value_parser = super::shard::parse_shard)]
    pub shard: Option<effopt::grasp::multistart::ShardSpec>,
    /// Grasp problems: keep the jaws from interpenetrating (the trapezoid keep-outs of thesis
    /// Sec. 3.5.3).
    #[arg(long)]
    pub jaw_keepout: bool,
    /// Grasp problems: re-solve each run that ends feasible but unconverged with the grasp QPs'
    /// active sets held; its answer counts only when `solved` (docs/auto-contacts.md).
    #[arg(long)]
    pub hold_active_set: bool,
    /// Contact problems: solve first with the SDF smoothed by a soft minimum of this radius
    /// (Appendix A's ridges), then re-solve exactly from there; the result and its status are
    /// always the exact problem's.
    #[arg(long, value_name = "RADIUS", value_parser = parse_radius)]
    pub smoothed_first: Option<f64>,
    /// Write solution.json only, no figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Contact problems: read Ipopt options from this file (`name value` per line). No option
    /// file is read otherwise, not even `./ipopt.opt`.
    #[arg(long, value_name = "FILE")]
    pub ipopt_options: Option<PathBuf>,

    /// Contact problems: refuse, before it is built, an NLP whose KKT matrix would have more
    /// non-zeros than this (default 20000000, about 1 GB; see docs/limits.md).
    #[arg(long, value_name = "COUNT")]
    pub max_kkt_nonzeros: Option<usize>,
    /// Contact problems: refuse a problem whose pair selection would test more (contact point,
    /// member) pairs than this (default 100000000; see docs/limits.md).
    #[arg(long, value_name = "COUNT")]
    pub max_pair_tests: Option<usize>,

    /// Linear solver of Ipopt's KKT systems: `auto` (MUMPS for KKT systems of at most 10 000
    /// rows, effopt's LDLᵀ above), `mumps` or `ldl` (the LDLᵀ at every size); see
    /// docs/linear-solver.md.
    #[arg(long, value_name = "SOLVER", default_value = "auto")]
    pub linear_solver: effopt::nlp::linear_solver::Choice,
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

/// One loaded problem, its file's text (read once) and where its outputs go.
struct Job {
    /// The name in messages (`<stdin>` for `-`).
    path: PathBuf,
    text: String,
    format: Format,
    problem: Problem,
    out: PathBuf,
}

/// The first flag given that does not apply to a problem of this kind, as a message.
fn inapplicable_flag(args: &Args, job: &Job) -> Option<String> {
    let (kind, flags): (&str, Vec<(&str, bool)>) = match job.problem {
        Problem::Contact(_) => (
            "contact",
            vec![
                ("--jobs", args.jobs.is_some()),
                ("--shard", args.shard.is_some()),
                ("--jaw-keepout", args.jaw_keepout),
                ("--hold-active-set", args.hold_active_set),
            ],
        ),
        Problem::Grasp(_) => (
            "grasp",
            vec![
                ("--smoothed-first", args.smoothed_first.is_some()),
                ("--ipopt-options", args.ipopt_options.is_some()),
            ],
        ),
        Problem::GraspQuality(_) => return None,
    };
    let (flag, _) = flags.into_iter().find(|(_, given)| *given)?;
    let applies = if kind == "contact" {
        "grasp problems only"
    } else {
        "contact problems only"
    };
    Some(format!(
        "{}: {flag} applies to {applies}, and this is a {kind} problem; leave it out (or solve the kinds separately)",
        job.path.display()
    ))
}

/// The JSON summary of one contact solve.
fn contact_summary(
    job: &Job,
    solution: &effopt::contact::solution::ContactSolution,
    detail: &str,
    files: &[PathBuf],
) -> Value {
    json!({
        "file": job.path.display().to_string(),
        "kind": "contact",
        "status": solution.status.to_string(),
        "objective": solution.objective,
        "iterations": solution.iterations,
        "seconds": solution.seconds,
        "max_violation": solution.max_violation,
        "detail": detail,
        "out": job.out.display().to_string(),
        "files": files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>(),
    })
}

/// The JSON summary of one grasp solve, from the solution file it wrote (when it did). With
/// `notes` (the problem and `--jaw-keepout`, for `--json`) it carries the stderr summary's
/// notes: incomplete designs and jaws that interpenetrate.
fn grasp_summary(job: &Job, notes: Option<(&effopt::grasp::problem::GraspProblem, bool)>) -> Value {
    let path = job.out.join("solution.json");
    let solution: Option<effopt::grasp::solution::GraspSolution> =
        super::figures::read_json(&path).ok();
    let mut v = json!({
        "file": job.path.display().to_string(),
        "kind": "grasp",
        "out": job.out.display().to_string(),
    });
    if let Some(s) = solution {
        let best = s.usable_best();
        v["status"] = json!(best.map_or_else(
            || s.solutions
                .first()
                .map_or("failed".to_owned(), |g| g.status.to_string()),
            |g| g.status.to_string()
        ));
        v["cost"] = json!(best.map(|g| g.cost));
        v["runs"] = json!(s.runs);
        v["kept"] = json!(s.solutions.len());
        v["seconds"] = json!(s.seconds);
        v["stopped"] = json!(s.stopped.map(|st| st.to_string()));
        // With --json the reasons are not printed on stderr: the file's own words.
        if let Some(why) = &s.infeasible {
            v["reason"] = json!(why);
        }
        if let Some((problem, jaw_keepout)) = notes {
            let mut all = super::grasp::incomplete_notes(&s);
            all.extend(super::grasp::interpenetration_notes(
                problem,
                &s,
                jaw_keepout,
            ));
            v["notes"] = json!(all);
        }
        v["solution"] = json!(path.display().to_string());
    } else {
        v["status"] = json!("failed");
        v["reason"] = json!("no solution file was written");
    }
    v
}

/// Solves every problem; exit 2 when any file is invalid (nothing solved), 3 when any solve
/// ended without a solution, 1 when an output could not be written.
pub fn run(args: &Args) -> Outcome {
    if input::is_stdin(&args.out) {
        eprintln!(
            "error: --out -: a solve writes a folder (solution.json, the figures, a copy of the problem), not a stream; name a folder, and add --json for the summary on stdout"
        );
        return Outcome::InvalidInput;
    }
    if let Some(e) = input::stdin_twice(&args.problems) {
        eprintln!("error: {e}");
        return Outcome::InvalidInput;
    }
    // An explicit `--linear-solver ldl` that cannot be honoured is said even without
    // `--verbose` (not under `--quiet` or `--json`, whose stderr keeps errors only).
    let asked_ldl = args.linear_solver == effopt::nlp::linear_solver::Choice::Ldl;
    super::use_linear_solver(
        args.linear_solver,
        args.verbose || (asked_ldl && !args.quiet && !args.json),
    );
    if args.verbose {
        // Ipopt's banner and iteration table, which the library keeps off stdout.
        effopt::nlp::set_log_sink(Some(std::sync::Arc::new(|line: &str| eprintln!("{line}"))));
    }
    let mut jobs = Vec::with_capacity(args.problems.len());
    let mut invalid = false;
    for path in &args.problems {
        match input::load(path, args.format) {
            Ok((problem, read)) => {
                let out = if args.problems.len() == 1 {
                    args.out.clone()
                } else if input::is_stdin(path) {
                    args.out.join("stdin")
                } else {
                    args.out.join(path.file_stem().unwrap_or(path.as_os_str()))
                };
                jobs.push(Job {
                    path: read.name,
                    text: read.text,
                    format: read.format,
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
    if let Some(e) = jobs.iter().find_map(|j| inapplicable_flag(args, j)) {
        eprintln!("error: {e}");
        return Outcome::InvalidInput;
    }
    if let Some(file) = &args.ipopt_options {
        if let Err(e) = std::fs::File::open(file) {
            eprintln!(
                "error: --ipopt-options {}: cannot read: {e}",
                file.display()
            );
            return Outcome::InvalidInput;
        }
    }
    // Every folder is locked before anything is solved or written: a batch is refused as a
    // whole when another effopt writes into one of its folders.
    let mut locks = Vec::with_capacity(jobs.len());
    for job in &jobs {
        match outdir::claim(&job.out) {
            Ok(lock) => locks.push(lock),
            Err(e) => {
                eprintln!("error: {e}");
                return Outcome::Error;
            }
        }
    }
    let mut outcome = Outcome::Success;
    let mut summaries = Vec::with_capacity(jobs.len());
    for (job, lock) in jobs.iter().zip(&locks) {
        let result = match &job.problem {
            Problem::Contact(p) => {
                let (result, summary) = solve_contact(args, job, lock, p);
                summaries.push(summary);
                result
            }
            Problem::Grasp(p) => match prepare_output(job, lock) {
                Ok(copy) => {
                    let jobs = args.jobs.unwrap_or_else(|| {
                        std::thread::available_parallelism().map_or(1, |n| n.get())
                    });
                    let options = super::grasp::RunOptions {
                        jobs,
                        shard: args.shard,
                        quiet: args.quiet,
                        figures: !args.no_figures,
                        jaw_keepout: args.jaw_keepout,
                        hold_active_set: args.hold_active_set,
                        time_limit: args.time_limit,
                        json: args.json,
                    };
                    // The workers and the shard's fingerprint read the copy: the problem
                    // file itself is read once (it may be a FIFO).
                    let result = super::grasp::solve(&copy, &job.path, p, &job.out, &options);
                    summaries.push(grasp_summary(
                        job,
                        args.json.then_some((p, args.jaw_keepout)),
                    ));
                    result
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    summaries.push(json!({
                        "file": job.path.display().to_string(),
                        "kind": "grasp",
                        "status": "failed",
                        "reason": e,
                    }));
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
    if args.json {
        outln!("{}", json!({ "problems": summaries }));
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

/// Removes the folder's earlier outputs and writes the copy of the problem file into it;
/// returns the copy's path.
fn prepare_output(job: &Job, lock: &OutputLock) -> Result<PathBuf, String> {
    outdir::remove_earlier_outputs(&job.out, lock)?;
    let ext = match job.format {
        Format::Toml => "toml",
        Format::Json => "json",
    };
    let copy = job.out.join(format!("problem.{ext}"));
    write_bytes_atomic(&copy, job.text.as_bytes())?;
    Ok(copy)
}

/// Writes bytes atomically (see [`effopt::io::write_bytes_atomic`]), the error as text.
pub fn write_bytes_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    effopt::io::write_bytes_atomic(path, bytes).map_err(|e| e.to_string())
}

/// The solve's formulation in one line: parameterization, Hessian, rows, rounds, and why the
/// status is what it is when that is not obvious.
fn contact_detail(o: &contact::ContactOutcome, tolerance: f64) -> String {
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
    if let Some(v) = violated_families(&o.violations, tolerance) {
        s.push_str(&format!("; {v}"));
    }
    s
}

/// The constraint families that the written point violates beyond `tolerance` (a length in
/// the problem's units), worst first, with `effopt verify`'s names: `max_violation` alone does
/// not say which constraint to look at. `None` when the point passes.
fn violated_families(v: &contact::constraints::Violations, tolerance: f64) -> Option<String> {
    let mut over: Vec<(&str, f64)> = [
        ("continuity (2.1)", v.continuity),
        ("non-penetration (2.2)", v.non_penetration),
        ("obstacles (2.3d)", v.obstacles),
        ("rate limits (2.3e-f)", v.rates),
    ]
    .into_iter()
    .filter(|(_, x)| *x > tolerance)
    .collect();
    over.sort_by(|a, b| b.1.total_cmp(&a.1));
    (!over.is_empty()).then(|| {
        let list: Vec<String> = over.iter().map(|(n, x)| format!("{n} {x:.2e}")).collect();
        format!("violated: {}", list.join(", "))
    })
}

/// Whether the `--ipopt-options` file sets `hessian_approximation limited-memory` (its last
/// line naming the option; an unreadable file is reported by the solve itself).
fn limited_memory_requested(file: Option<&Path>) -> bool {
    file.and_then(|f| {
        effopt::nlp::options::option_file_value(f, "hessian_approximation")
            .ok()
            .flatten()
    })
    .is_some_and(|v| v == "limited-memory")
}

/// Solves one contact problem; returns the outcome and the problem's JSON summary.
fn solve_contact(
    args: &Args,
    job: &Job,
    lock: &OutputLock,
    problem: &ContactProblem,
) -> (Outcome, Value) {
    let failed = |reason: String| {
        json!({
            "file": job.path.display().to_string(),
            "kind": "contact",
            "status": "failed",
            "reason": reason,
        })
    };
    if let Err(e) = prepare_output(job, lock) {
        eprintln!("error: {e}");
        return (Outcome::Error, failed(e));
    }
    let label = terminal_safe(
        &problem
            .name
            .clone()
            .unwrap_or_else(|| job.path.display().to_string()),
    );
    let started = Instant::now();
    let mut observer =
        SolveObserver::new(&label, started, args.time_limit, show_progress(args.quiet));
    let options = SolveOptions {
        verbose: args.verbose,
        smoothed_first: args
            .smoothed_first
            .map(|radius| effopt::geometry::composite::Smoothing::SoftMin { radius }),
        ipopt_option_file: args.ipopt_options.clone(),
        // An option file that asks for the limited-memory Hessian gets an NLP built without
        // the exact one, so that the summary's "Hessian" says what ran.
        exact_hessian: !limited_memory_requested(args.ipopt_options.as_deref()),
        limits: {
            let d = contact::budget::SizeLimits::default();
            contact::budget::SizeLimits {
                max_kkt_nonzeros: args.max_kkt_nonzeros.unwrap_or(d.max_kkt_nonzeros),
                max_pair_tests: args.max_pair_tests.unwrap_or(d.max_pair_tests),
            }
        },
        // The same flag and deadline as the observer's, polled while the NLP is built.
        stop: contact::budget::StopCheck {
            flag: Some(super::observe::interrupt_flag()),
            deadline: args.time_limit.map(|t| started + t),
        },
        ..SolveOptions::default()
    };
    let result = contact::solve_with_costs(problem, &options, Vec::new(), Some(&mut observer));
    observer.finish();
    let (mut solution, detail) = match result {
        Ok(o) => {
            let detail =
                contact_detail(&o, effopt::contact::scale::ContactScale::tolerance(problem));
            (o.solution, detail)
        }
        Err(e) => {
            eprintln!("error: {}: {e}", job.path.display());
            return (Outcome::Error, failed(e.to_string()));
        }
    };
    if solution.status == Status::Interrupted
        && observer.stop_reason() == Some(StopReason::TimeLimit)
    {
        solution.time_limited(effopt::contact::scale::ContactScale::tolerance(problem));
    }
    let path = job.out.join("solution.json");
    if let Err(e) = write_json_atomic(&path, &solution) {
        eprintln!("error: {e}");
        return (Outcome::Error, failed(e.to_string()));
    }
    // The figures stop on the same signals as the solve and within `--time-limit` of their
    // own start; after a solve stopped by a signal none are made (the user asked to stop).
    let interrupted = super::observe::interrupted();
    let figures = if args.no_figures || interrupted {
        Ok(super::figures::ContactFigures {
            files: Vec::new(),
            no_profile: None,
        })
    } else {
        let stop = super::figures::StopCheck::new(args.time_limit);
        super::figures::write_contact_figures(problem, &solution, &job.out, &stop)
    };
    let mut files = vec![path.clone()];
    files.extend(figures.iter().flat_map(|f| f.files.iter().cloned()));
    let summary = contact_summary(job, &solution, &detail, &files);
    if !args.quiet && !args.json {
        eprintln!(
            "{label}: {} | objective {} | {} iterations ({}) | {:.3} s | max violation {}\n  {detail}\n  wrote {}",
            solution.status,
            super::verify::shown(solution.objective, 6),
            solution.iterations,
            solution.linear_solver.map_or("no solve", |l| l.name()),
            solution.seconds,
            super::verify::shown(solution.max_violation, 2),
            path.display()
        );
        for f in figures.iter().flat_map(|f| &f.files) {
            eprintln!("  wrote {}", f.display());
        }
        if let Some(why) = figures.as_ref().ok().and_then(|f| f.no_profile.as_ref()) {
            eprintln!("  {why}");
        }
        if interrupted && !args.no_figures {
            eprintln!("  no figures: interrupted");
        }
    }
    if let Err(e) = figures {
        // solution.json is written; the figures are not: a failed write is an error.
        eprintln!("error: {}: no figures: {e}", job.path.display());
        return (Outcome::Error, summary);
    }
    let outcome = if solution.status.is_usable() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    };
    (outcome, summary)
}
