//! Gripper design in one call, the grasp counterpart of [`crate::contact::solve`]: the
//! multi-start of thesis Sec. 3.1.2 (many runs of Problem (3.4) from randomized starts), the
//! selection of the best `keep` distinct designs and their jaws.
//!
//! [`design`] refuses an invalid problem, runs the requested runs through an [`Executor`]
//! ([`Sequential`], in this process, by default), reports every finished run to a
//! [`DesignObserver`], and selects over the runs done. Each run is deterministic in
//! `(seed, run index)` ([`crate::grasp::multistart::run_rng`]), so the result does not depend
//! on the executor nor on the order in which it finishes the runs.
//!
//! # Designing a gripper in code
//! See `examples/embed_grasp.rs` for a problem built in code; with a problem file:
//! ```no_run
//! use effopt::grasp::design::{design, DesignSettings, Sequential};
//! use effopt::io::{load_problem, Problem};
//!
//! let Ok(Problem::Grasp(problem)) = load_problem("problems/grasp-torque.toml") else {
//!     panic!("a grasp design problem");
//! };
//! let settings = DesignSettings::new().runs(4).seed(7);
//! let result = design(&problem, &settings, &mut Sequential, None).unwrap();
//! println!("{} of {} runs done", result.runs_done, result.runs_requested);
//! ```

mod executor;

pub use executor::{run_in_process, Executor, ExecutorError, RunControl, Sequential};

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::grasp::multistart::{self, MultistartSettings, RunOutcome, ShardOutcomes, ShardSpec};
use crate::grasp::nlp::keepout::KeepoutSettings;
use crate::grasp::problem::GraspProblem;
use crate::grasp::solution::GraspSolution;
use crate::nlp::Status;

/// Errors of [`design`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum GraspError {
    /// The problem violates an invariant of [`GraspProblem`] (the message is the file
    /// loader's: the field, what is wrong, what was expected).
    #[error("invalid grasp design problem: {0}")]
    InvalidProblem(#[from] crate::problem::ProblemError),
    /// The settings ask for something impossible.
    #[error("invalid design settings: {0}")]
    InvalidSettings(String),
    /// The executor could not run the runs at all.
    #[error(transparent)]
    Executor(#[from] ExecutorError),
}

/// Settings of [`design`] beyond the problem's own fields. Build with [`DesignSettings::new`]
/// (the defaults) and the builder methods.
#[derive(Debug, Clone, Default)]
pub struct DesignSettings {
    /// The number of runs; default `None`: the problem's `restarts`.
    pub runs: Option<usize>,
    /// The seed of the randomized starts; default `None`: the problem's `seed`.
    pub seed: Option<u64>,
    /// How many distinct designs are reported; default `None`: the problem's `keep`.
    pub keep: Option<usize>,
    /// Which of the runs to do (`index, index + count, ...`); default
    /// [`ShardSpec::whole`]: all of them. Shards' kept outcomes merge into the
    /// single-machine result ([`ShardOutcomes::merge`]).
    pub shard: Option<ShardSpec>,
    /// No run is started after this long (the runs under way finish); default `None`: no
    /// limit. The result then says [`Status::TimeLimit`] in `stopped`.
    pub time_limit: Option<Duration>,
    /// When set to `true` (by another thread, a signal handler) no run is started any more
    /// (the runs under way finish); default `None`. The result then says
    /// [`Status::Interrupted`] in `stopped`.
    pub stop: Option<Arc<AtomicBool>>,
    /// The settings of each run (NLP, starts, jaws); default
    /// [`MultistartSettings::default`].
    pub multistart: MultistartSettings,
}

impl DesignSettings {
    /// The defaults (see each field).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets [`DesignSettings::runs`].
    pub fn runs(mut self, runs: usize) -> Self {
        self.runs = Some(runs);
        self
    }

    /// Sets [`DesignSettings::seed`].
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = Some(seed);
        self
    }

    /// Sets [`DesignSettings::keep`].
    pub fn keep(mut self, keep: usize) -> Self {
        self.keep = Some(keep);
        self
    }

    /// Sets [`DesignSettings::shard`].
    pub fn shard(mut self, shard: ShardSpec) -> Self {
        self.shard = Some(shard);
        self
    }

    /// Sets [`DesignSettings::time_limit`].
    pub fn time_limit(mut self, limit: Duration) -> Self {
        self.time_limit = Some(limit);
        self
    }

    /// Sets [`DesignSettings::stop`].
    pub fn stop_flag(mut self, flag: Arc<AtomicBool>) -> Self {
        self.stop = Some(flag);
        self
    }

    /// Sets [`DesignSettings::multistart`].
    pub fn multistart(mut self, settings: MultistartSettings) -> Self {
        self.multistart = settings;
        self
    }

    /// Adds the jaw-jaw keep-outs of Sec. 3.5.3 (default settings) to every run's NLP.
    pub fn jaw_keepout(mut self) -> Self {
        self.multistart.nlp.jaw_keepout = Some(KeepoutSettings::default());
        self
    }
}

/// Where a design stands after a run finished, for a [`DesignObserver`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignProgress {
    /// Runs finished so far.
    pub done: usize,
    /// Runs requested (this shard's).
    pub total: usize,
    /// The lowest cost of a usable run so far (internal units, dimensionless).
    pub best_cost: Option<f64>,
}

/// Watches a [`design`]: told of every finished run, in the order the executor finishes them.
pub trait DesignObserver {
    /// Run `outcome.run` finished.
    fn run_finished(&mut self, outcome: &RunOutcome, progress: &DesignProgress);
}

/// The result of [`design`].
#[derive(Debug, Clone, PartialEq)]
pub struct GraspDesign {
    /// The contract's `solution.json`: the best distinct designs over the runs done, best
    /// first, with `seconds` the wall time of the design and `stopped` why it ended early.
    pub solution: GraspSolution,
    /// The kept outcomes (what a shard writes for a merge).
    pub kept: ShardOutcomes,
    /// Runs requested (this shard's).
    pub runs_requested: usize,
    /// Runs done.
    pub runs_done: usize,
    /// The failed runs, `(run, reason)`, in run order.
    pub failures: Vec<(usize, String)>,
    /// Runs whose start was not QP-feasible.
    pub infeasible_starts: usize,
    /// The problem as designed (with the settings' `runs`, `seed` and `keep`).
    pub problem: GraspProblem,
}

impl GraspDesign {
    /// Why the design stopped before every requested run was done: [`Status::Interrupted`]
    /// or [`Status::TimeLimit`]; `None` when all were done.
    pub fn stopped(&self) -> Option<Status> {
        self.solution.stopped
    }
}

/// Designs a gripper for `problem` (Problem (3.4), multi-start of Sec. 3.1.2).
///
/// `executor` runs the runs (pass [`Sequential`] to run them in this process, one after the
/// other: Ipopt 3.11 with MUMPS does not solve twice at once in one process);
/// `observer`, when given, is told of each finished run.
///
/// # Errors
/// [`GraspError::InvalidProblem`] for a problem that fails [`GraspProblem::validate`] (with
/// the settings' overrides applied), [`GraspError::InvalidSettings`] for `runs = 0` or
/// `keep = 0`, [`GraspError::Executor`] when the executor cannot run at all. Runs that fail
/// are not errors: they are counted in [`GraspDesign::failures`].
pub fn design(
    problem: &GraspProblem,
    settings: &DesignSettings,
    executor: &mut dyn Executor,
    observer: Option<&mut dyn DesignObserver>,
) -> Result<GraspDesign, GraspError> {
    let started = Instant::now();
    let problem = with_overrides(problem, settings)?;
    problem.validate()?;
    let spec = settings.shard.unwrap_or_else(ShardSpec::whole);
    if spec.count == 0 || spec.index >= spec.count {
        return Err(GraspError::InvalidSettings(format!(
            "shard {}/{} does not exist (0 <= index < count)",
            spec.index, spec.count
        )));
    }
    let runs: Vec<usize> = spec.runs(problem.restarts).collect();
    let deadline = settings.time_limit.map(|t| started + t);
    let mut control = RunControl::new(
        &problem,
        runs.len(),
        deadline,
        settings.stop.clone(),
        observer,
    );
    executor.execute(&problem, &settings.multistart, &runs, &mut control)?;
    let mut outcomes = control.into_outcomes();
    outcomes.sort_by_key(|o| o.run);
    // A run reported twice (an executor's mistake) counts once.
    outcomes.dedup_by_key(|o| o.run);
    outcomes.retain(|o| runs.binary_search(&o.run).is_ok());
    let failures: Vec<(usize, String)> = outcomes
        .iter()
        .filter(|o| o.status == Status::Failed)
        .map(|o| {
            let why = o.failure.as_deref().unwrap_or("no reason recorded");
            (o.run, why.to_owned())
        })
        .collect();
    let infeasible_starts = outcomes.iter().filter(|o| !o.start.feasible).count();
    let runs_done = outcomes.len();
    let stopped = (runs_done < runs.len()).then(|| {
        if settings
            .stop
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
        {
            Status::Interrupted
        } else {
            Status::TimeLimit
        }
    });
    let kept = ShardOutcomes::from_outcomes(outcomes, problem.keep);
    let mut solution = multistart::select_merged(&kept);
    solution.seconds = started.elapsed().as_secs_f64();
    solution.stopped = stopped;
    Ok(GraspDesign {
        solution,
        kept,
        runs_requested: runs.len(),
        runs_done,
        failures,
        infeasible_starts,
        problem,
    })
}

/// The problem with the settings' `runs`, `seed` and `keep`.
fn with_overrides(
    problem: &GraspProblem,
    settings: &DesignSettings,
) -> Result<GraspProblem, GraspError> {
    let mut p = problem.clone();
    if let Some(runs) = settings.runs {
        if runs == 0 {
            return Err(GraspError::InvalidSettings(
                "runs = 0: at least one run".into(),
            ));
        }
        p.restarts = runs;
        if settings.keep.is_none() {
            p.keep = p.keep.min(runs);
        }
    }
    if let Some(seed) = settings.seed {
        p.seed = seed;
    }
    if let Some(keep) = settings.keep {
        if keep == 0 || keep > p.restarts {
            return Err(GraspError::InvalidSettings(format!(
                "keep = {keep}: from 1 to the number of runs ({})",
                p.restarts
            )));
        }
        p.keep = keep;
    }
    Ok(p)
}

#[cfg(test)]
mod tests;
