//! Grasp design from the command line: how the runs of [`effopt::grasp::design::design`]
//! (the multi-start of thesis Sec. 3.1.2) execute, across worker processes and shards, and the
//! shards' merge.
//!
//! Ipopt 3.11 with MUMPS cannot run two solves in one process at once, so `--jobs N` spawns N
//! copies of this binary as workers (`effopt worker PROBLEM`, hidden). The parent hands each
//! worker one run index at a time and reads one JSON `RunOutcome` per line back, over a socket
//! of their own (not the worker's stdout), so fast workers take more runs. Every run is
//! deterministic in `(seed, run index)`, so the result does not depend on `--jobs` nor on how
//! runs were spread. A worker
//! that dies mid-run has that run counted as failed, and a fresh worker takes its place (the
//! worker side and the parent's handle on a worker process are in `super::worker`).
//!
//! `--shard I/N` runs the runs `I, I + N, ...` and writes, beside `solution.json`, the shard's
//! kept outcomes to `shard.json`; `effopt merge DIR...` combines shard folders into exactly
//! the result of one machine running everything.

use std::path::{Path, PathBuf};
use std::sync::mpsc;

use effopt::grasp::design::{
    self, run_in_process, DesignObserver, DesignProgress, DesignSettings, Executor, ExecutorError,
    RunControl, Sequential,
};
use effopt::grasp::multistart::{self, MultistartSettings, RunOutcome, ShardOutcomes, ShardSpec};
use effopt::grasp::nlp::keepout::KeepoutSettings;
use effopt::grasp::nlp::GraspSettings;
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::recheck::recheck_design;
use effopt::grasp::solution::{GraspSolution, GripperSolution};
use effopt::io::{load_problem, write_json_atomic, Problem};
use effopt::nlp::Status;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use super::worker::Worker;
use super::Outcome;

/// Loads `path` as a grasp design problem; on any error prints it (`not_grasp` for a file of
/// another kind) and returns the exit outcome.
pub(super) fn load_grasp_problem(path: &Path, not_grasp: &str) -> Result<GraspProblem, Outcome> {
    match load_problem(path) {
        Ok(Problem::Grasp(p)) => Ok(p),
        Ok(_) => {
            eprintln!("error: {}: {not_grasp}", path.display());
            Err(Outcome::InvalidInput)
        }
        Err(e) => {
            eprintln!("error: {e}");
            Err(Outcome::InvalidInput)
        }
    }
}

/// What a shard writes beside its `solution.json`, for `effopt merge`.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFile {
    /// Which shard.
    pub shard: ShardSpec,
    /// The problem's restarts (all shards).
    pub restarts: usize,
    /// The problem's seed.
    pub seed: u64,
    /// FNV-1a hash of the problem file's bytes: shards of different problems are refused.
    pub problem_hash: String,
    /// The shard's kept outcomes.
    pub outcomes: ShardOutcomes,
}

/// FNV-1a, 64 bits: a stable fingerprint of the problem file (not a security measure).
pub fn fingerprint(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The multi-start settings: the library's defaults, with the jaw-jaw keep-outs of Sec. 3.5.3
/// and the held re-solve (`GraspSettings::hold_active_set`) when asked for.
pub fn settings(jaw_keepout: bool, hold_active_set: bool) -> MultistartSettings {
    let mut s = MultistartSettings::default();
    s.nlp.hold_active_set = hold_active_set;
    if jaw_keepout {
        s.nlp.jaw_keepout = Some(KeepoutSettings::default());
    }
    s
}

/// The progress line of a design: runs done, rate, elapsed time and the best cost so far.
struct Progress(ProgressBar);

impl Progress {
    fn new(total: usize) -> Self {
        let bar = ProgressBar::new(total as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{bar:30} {pos}/{len} runs  {per_sec}  {elapsed_precise}  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Self(bar)
    }
}

impl DesignObserver for Progress {
    fn run_finished(&mut self, _outcome: &RunOutcome, progress: &DesignProgress) {
        self.0.set_position(progress.done as u64);
        if let Some(best) = progress.best_cost {
            self.0.set_message(format!("best cost {best:.6e}"));
        }
    }
}

/// Runs the runs on `jobs` worker processes (`effopt worker PROBLEM`), one run at a time per
/// worker so fast workers take more runs; with `jobs <= 1`, a single run, or the runs no
/// worker could be started for, in this process. After a stop request no new run is started
/// and the runs under way finish.
pub struct WorkerPool<'a> {
    /// The problem file the workers read (the output folder's copy).
    pub problem_path: &'a Path,
    /// Worker processes.
    pub jobs: usize,
    /// The workers' `--jaw-keepout`.
    pub jaw_keepout: bool,
    /// The workers' `--hold-active-set`.
    pub hold_active_set: bool,
}

impl WorkerPool<'_> {
    /// The workers' flags: `--jaw-keepout`, `--hold-active-set`.
    fn flags(&self) -> [bool; 2] {
        [self.jaw_keepout, self.hold_active_set]
    }
}

impl Executor for WorkerPool<'_> {
    fn execute(
        &mut self,
        problem: &GraspProblem,
        settings: &MultistartSettings,
        runs: &[usize],
        control: &mut RunControl<'_>,
    ) -> Result<(), ExecutorError> {
        let mut pending = runs.iter().copied();
        if self.jobs > 1 && runs.len() > 1 {
            let exe = std::env::current_exe().map_err(|e| {
                ExecutorError::new(format!(
                    "cannot find the effopt binary to start workers: {e}"
                ))
            })?;
            let spawn = |id, tx| Worker::spawn(&exe, self.problem_path, self.flags(), id, tx);
            let (tx, rx) = mpsc::channel::<(usize, Option<RunOutcome>)>();
            let mut workers: Vec<Worker> = Vec::new();
            let mut in_flight = 0usize;
            for id in 0..self.jobs.min(runs.len()) {
                let mut w = spawn(id, tx.clone()).map_err(ExecutorError::new)?;
                if !control.should_stop() {
                    if let Some(r) = pending.next() {
                        w.assign(r);
                        in_flight += 1;
                    }
                }
                workers.push(w);
            }
            while in_flight > 0 {
                let (id, result) = rx
                    .recv()
                    .map_err(|_| ExecutorError::new("the workers' channel closed"))?;
                let run = workers[id].current.take();
                in_flight -= 1;
                let died = result.is_none();
                match result {
                    Some(o) => control.report(o),
                    None => {
                        // The worker died: its run counts as failed; a fresh worker replaces
                        // it if there is more to do.
                        if let Some(r) = run {
                            control.report_failed(r, "the worker process died");
                        }
                        workers[id].reap();
                    }
                }
                if control.should_stop() || pending.len() == 0 {
                    continue;
                }
                if died {
                    match spawn(id, tx.clone()) {
                        Ok(w) => workers[id] = w,
                        // This slot stays empty; the others go on (and if none is left, the
                        // remaining runs are done in this process below).
                        Err(_) => continue,
                    }
                }
                if let Some(r) = pending.next() {
                    workers[id].assign(r);
                    in_flight += 1;
                }
            }
            for w in &mut workers {
                w.close();
            }
        }
        // In this process: every run without workers, or those no worker could be started for.
        let rest: Vec<usize> = pending.collect();
        Sequential.execute(problem, settings, &rest, control)
    }
}

/// One run with panics caught: a panicking run is counted as failed, the others carry on.
pub(super) fn run_guarded(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
) -> RunOutcome {
    run_in_process(problem, run, settings)
}

/// The notes of the kept designs that are not complete (their jaws could not be built).
pub(super) fn incomplete_notes(solution: &GraspSolution) -> Vec<String> {
    solution
        .solutions
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.complete)
        .map(|(i, s)| {
            let why = s.reason.as_deref().unwrap_or("no jaw polygons");
            format!("design {} (run {}) is incomplete: {why}", i + 1, s.run)
        })
        .collect()
}

/// The notes of the kept designs whose jaws interpenetrate while closing (thesis Sec. 3.5.3):
/// `effopt verify`'s family "jaw interpenetration", which is reported but not counted in a
/// design's status, so a `solved` or `feasible` design may have it. The overlap is written in
/// the file's length unit (the overlap area over the largest object's diagonal).
pub(super) fn interpenetration_notes(
    problem: &GraspProblem,
    solution: &GraspSolution,
    jaw_keepout: bool,
) -> Vec<String> {
    let nlp = settings(jaw_keepout, false).nlp;
    solution
        .solutions
        .iter()
        .enumerate()
        .filter_map(|(i, s)| interpenetration_note(problem, s, i + 1, &nlp))
        .collect()
}

/// The note of one kept design (`rank`, from 1) whose jaws interpenetrate while closing, or
/// `None` when they do not or the design has no jaws. `effopt export` writes it for the design it
/// exports, `effopt solve` and `merge` for every kept design.
pub(super) fn interpenetration_note(
    problem: &GraspProblem,
    design: &GripperSolution,
    rank: usize,
    nlp: &GraspSettings,
) -> Option<String> {
    design.jaws.as_ref()?;
    let check = recheck_design(problem, design, nlp).ok()?;
    let family = check.verification.jaw_interpenetration?;
    (!family.passed).then(|| {
        format!(
            "design {rank} (run {}, {}): its jaws interpenetrate by {:.3e}{} (the overlap \
             area over the largest object's diagonal, in the file's length unit); \
             `effopt verify` reports this but does not count it in the status{}",
            design.run,
            design.status,
            family.violation * check.length,
            family.at.map(|at| format!(" {at}")).unwrap_or_default(),
            if nlp.jaw_keepout.is_some() {
                ""
            } else {
                "; `--jaw-keepout` keeps the jaws apart (Sec. 3.5.3)"
            }
        )
    })
}

/// How `effopt solve` runs a grasp design problem.
#[derive(Debug, Clone, Copy)]
pub struct RunOptions {
    /// Worker processes (1: in this process).
    pub jobs: usize,
    /// The shard to run, if not all.
    pub shard: Option<ShardSpec>,
    /// No progress and no summary.
    pub quiet: bool,
    /// Write the figures.
    pub figures: bool,
    /// The jaw-jaw keep-outs of Sec. 3.5.3.
    pub jaw_keepout: bool,
    /// `--hold-active-set`.
    pub hold_active_set: bool,
    /// `--time-limit`: no run is started after this long (the runs under way finish).
    pub time_limit: Option<std::time::Duration>,
    /// `--json`: the summary goes to stdout as JSON (written by the caller), so none on
    /// stderr; errors still go there.
    pub json: bool,
}

/// Solves a grasp design problem: the shard's runs, the selection, the jaws and the files.
/// `problem_path` is the copy the workers read; `given` the path the user gave, which labels
/// the summary of an unnamed problem and its errors.
pub fn solve(
    problem_path: &Path,
    given: &Path,
    problem: &GraspProblem,
    out: &Path,
    options: &RunOptions,
) -> Outcome {
    let RunOptions {
        jobs,
        shard,
        quiet,
        figures,
        jaw_keepout,
        hold_active_set,
        time_limit,
        json,
    } = *options;
    // Ctrl-C: no new runs, the runs under way finish, the result so far is written (a second
    // Ctrl-C exits at once).
    let stop = super::observe::interrupt_flag();
    let spec = shard.unwrap_or_else(ShardSpec::whole);
    let mut design_settings = DesignSettings::new()
        .shard(spec)
        .stop_flag(stop)
        .multistart(settings(jaw_keepout, hold_active_set));
    design_settings.time_limit = time_limit;
    let mut executor = WorkerPool {
        problem_path,
        jobs,
        jaw_keepout,
        hold_active_set,
    };
    let mut progress = super::observe::show_progress(quiet)
        .then(|| Progress::new(spec.runs(problem.restarts).count()));
    let result = design::design(
        problem,
        &design_settings,
        &mut executor,
        progress.as_mut().map(|p| p as &mut dyn DesignObserver),
    );
    if let Some(p) = &progress {
        p.0.finish_and_clear();
    }
    let design = match result {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return Outcome::Error;
        }
    };
    let failures: Vec<String> = design
        .failures
        .iter()
        .map(|(run, why)| format!("run {run} failed: {why}"))
        .collect();
    let failed = failures.len();
    let infeasible_starts = design.infeasible_starts;
    let done = design.runs_done;
    let stopped = design.stopped().map(|s| {
        if s == Status::Interrupted {
            "interrupted"
        } else {
            "time limit"
        }
    });
    // A shard stopped early is not the slice `effopt merge` expects: no shard.json for it, and
    // none left over from an earlier run into the same folder.
    if spec.count > 1 && stopped.is_some() {
        if let Err(e) = std::fs::remove_file(out.join("shard.json")) {
            if e.kind() != std::io::ErrorKind::NotFound {
                eprintln!(
                    "error: cannot remove the old {}: {e}",
                    out.join("shard.json").display()
                );
                return Outcome::Error;
            }
        }
    }
    if spec.count > 1 && stopped.is_none() {
        let bytes = std::fs::read(problem_path).unwrap_or_default();
        let file = ShardFile {
            shard: spec,
            restarts: problem.restarts,
            seed: problem.seed,
            problem_hash: fingerprint(&bytes),
            outcomes: design.kept.clone(),
        };
        if let Err(e) = write_json_atomic(out.join("shard.json"), &file) {
            eprintln!("error: {e}");
            return Outcome::Error;
        }
    }
    let runs_requested = design.runs_requested;
    let solution = design.solution;
    let notes = incomplete_notes(&solution);
    let path = out.join("solution.json");
    if let Err(e) = write_json_atomic(&path, &solution) {
        eprintln!("error: {e}");
        return Outcome::Error;
    }
    // A figure that cannot be written is an error (exit 1); solution.json is written.
    let (written, figure_error) = if figures {
        match super::figures::write_grasp_figures(problem, &solution, out) {
            Ok(w) => (w, None),
            Err(e) => (Vec::new(), Some(e)),
        }
    } else {
        (Vec::new(), None)
    };
    let best = solution.solutions.first();
    if !quiet && !json {
        let label = super::terminal_safe(
            &problem
                .name
                .clone()
                .unwrap_or_else(|| given.display().to_string()),
        );
        eprintln!(
            "{label}: {} of {} runs done{}{} | {} failed, {} starts not QP-feasible | best {}{} | cost {} | max violation {} | {:.2} s\n  wrote {}",
            done,
            runs_requested,
            if spec.count > 1 { format!(" (shard {}/{})", spec.index, spec.count) } else { String::new() },
            stopped.map(|why| format!(", stopped early: {why}")).unwrap_or_default(),
            failed,
            infeasible_starts,
            best.map(|b| b.status.to_string()).unwrap_or_else(|| "none".into()),
            best.and_then(|b| b.linear_solver).map(|l| format!(" ({})", l.name())).unwrap_or_default(),
            best.map(|b| format!("{:.6e}", b.cost)).unwrap_or_else(|| "-".into()),
            best.map(|b| format!("{:.2e}", b.max_violation)).unwrap_or_else(|| "-".into()),
            solution.seconds,
            path.display()
        );
        for f in &written {
            eprintln!("  wrote {}", f.display());
        }
        for n in notes
            .into_iter()
            .chain(interpenetration_notes(problem, &solution, jaw_keepout))
        {
            eprintln!("  note: {n}");
        }
        if let Some(why) = &solution.infeasible {
            eprintln!("  infeasible: {why}");
        }
        const SHOWN: usize = 5;
        for f in failures.iter().take(SHOWN) {
            eprintln!("  {f}");
        }
        if failed > SHOWN {
            eprintln!("  ... and {} more failed runs", failed - SHOWN);
        }
        if stopped.is_some() && spec.count > 1 {
            eprintln!(
                "  note: no shard.json: a shard stopped early cannot be merged; run it again"
            );
        }
    }
    if let Some(e) = figure_error {
        eprintln!("error: {}: no figures: {e}", given.display());
        return Outcome::Error;
    }
    // A multi-start stopped early (a signal or `--time-limit`) did not do the runs asked for:
    // exit 3 even when its best design is usable, so that a script cannot take part of the
    // runs for all of them (docs/limits.md, exit statuses).
    if solution.usable_best().is_some() && stopped.is_none() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    }
}

/// Arguments of `effopt merge`.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Shard output folders (each with `shard.json` and `problem.*` written by
    /// `effopt solve --shard I/N`).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
    /// Output folder for the merged `solution.json`.
    #[arg(long, short)]
    out: PathBuf,
    /// No summary.
    #[arg(long, short)]
    quiet: bool,
}

fn find_problem(dir: &Path) -> Option<PathBuf> {
    ["problem.toml", "problem.json"]
        .iter()
        .map(|n| dir.join(n))
        .find(|p| p.exists())
}

/// Merges shard folders into the single-machine result.
pub fn merge(args: &MergeArgs) -> Outcome {
    let mut files = Vec::new();
    for dir in &args.shards {
        let path = dir.join("shard.json");
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("error: {}: cannot read: {e}; pass folders written by `effopt solve --shard I/N`", path.display());
                return Outcome::InvalidInput;
            }
        };
        match serde_json::from_str::<ShardFile>(&text) {
            Ok(f) => files.push(f),
            Err(e) => {
                eprintln!(
                    "error: {}:{}:{}: not a shard file: {e}",
                    path.display(),
                    e.line(),
                    e.column()
                );
                return Outcome::InvalidInput;
            }
        }
    }
    let first = &files[0];
    let count = first.shard.count;
    let mut seen = vec![false; count];
    for (f, dir) in files.iter().zip(&args.shards) {
        if f.problem_hash != first.problem_hash
            || f.seed != first.seed
            || f.restarts != first.restarts
            || f.shard.count != count
        {
            eprintln!(
                "error: {}: this shard belongs to another problem, seed or shard count than {}",
                dir.display(),
                args.shards[0].display()
            );
            return Outcome::InvalidInput;
        }
        if std::mem::replace(&mut seen[f.shard.index], true) {
            eprintln!(
                "error: {}: shard {}/{count} given twice",
                dir.display(),
                f.shard.index
            );
            return Outcome::InvalidInput;
        }
    }
    if let Some(missing) = seen.iter().position(|s| !s) {
        eprintln!("error: shard {missing}/{count} is missing; merge needs all {count} shards");
        return Outcome::InvalidInput;
    }
    let Some(problem_path) = find_problem(&args.shards[0]) else {
        eprintln!(
            "error: {}: no problem.toml or problem.json beside shard.json",
            args.shards[0].display()
        );
        return Outcome::InvalidInput;
    };
    let problem = match load_grasp_problem(&problem_path, "not a grasp design problem") {
        Ok(p) => p,
        Err(outcome) => return outcome,
    };
    let merged = ShardOutcomes::merge(
        files.into_iter().map(|f| f.outcomes).collect(),
        problem.keep,
    );
    let solution = multistart::select_merged(&merged);
    let notes = incomplete_notes(&solution);
    if let Err(e) = std::fs::create_dir_all(&args.out) {
        eprintln!("error: cannot create {}: {e}", args.out.display());
        return Outcome::Error;
    }
    let path = args.out.join("solution.json");
    if let Err(e) = write_json_atomic(&path, &solution) {
        eprintln!("error: {e}");
        return Outcome::Error;
    }
    if !args.quiet {
        eprintln!(
            "merged {count} shards ({} runs) into {}",
            solution.runs,
            path.display()
        );
        for n in notes
            .into_iter()
            .chain(interpenetration_notes(&problem, &solution, false))
        {
            eprintln!("  note: {n}");
        }
    }
    // As `effopt solve`: 0 when the merged best design is usable, 3 otherwise.
    if solution.usable_best().is_some() {
        Outcome::Success
    } else {
        Outcome::NoSolution
    }
}
