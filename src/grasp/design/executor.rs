//! How the runs of a [`super::design`] are executed: the [`Executor`] trait, its
//! [`RunControl`] (stop requests, time limit, reporting), and the in-process [`Sequential`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use thiserror::Error;

use super::{DesignObserver, DesignProgress};
use crate::grasp::cost::file_cost_terms;
use crate::grasp::multistart::{self, MultistartSettings, RunOutcome};
use crate::grasp::problem::GraspProblem;

/// An executor could not run the runs at all (a run that fails is an outcome, not this).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("the runs could not be executed: {reason}")]
pub struct ExecutorError {
    /// Why, in words.
    pub reason: String,
}

impl ExecutorError {
    /// An error with this reason.
    pub fn new(reason: impl Into<String>) -> Self {
        Self {
            reason: reason.into(),
        }
    }
}

/// Runs the runs of a design: in this process ([`Sequential`]), or elsewhere (the `effopt`
/// command line's worker processes).
///
/// An implementation must, for each run index it is given, either report exactly one
/// [`RunOutcome`] with that `run` ([`RunControl::report`]; a run that could not be done is
/// reported as [`RunOutcome::failed`]) or leave it out because [`RunControl::should_stop`]
/// said so before the run was started. Each outcome must be what
/// [`multistart::run_isolated`] returns for `(problem, run, settings)` with the problem's own
/// cost terms, so that the result does not depend on the executor.
pub trait Executor {
    /// Runs `runs` of `problem` with `settings`, reporting each through `control`.
    ///
    /// # Errors
    /// [`ExecutorError`] when nothing can be run (the runs reported so far are dropped).
    fn execute(
        &mut self,
        problem: &GraspProblem,
        settings: &MultistartSettings,
        runs: &[usize],
        control: &mut RunControl<'_>,
    ) -> Result<(), ExecutorError>;
}

/// The in-process executor: the runs one after the other, each with its panics caught
/// ([`multistart::run_isolated`]).
#[derive(Debug, Clone, Copy, Default)]
pub struct Sequential;

impl Executor for Sequential {
    fn execute(
        &mut self,
        problem: &GraspProblem,
        settings: &MultistartSettings,
        runs: &[usize],
        control: &mut RunControl<'_>,
    ) -> Result<(), ExecutorError> {
        for &run in runs {
            if control.should_stop() {
                break;
            }
            control.report(run_in_process(problem, run, settings));
        }
        Ok(())
    }
}

/// One run in this process with the problem's own cost terms and its panics caught: what
/// every [`Executor`] must reproduce.
pub fn run_in_process(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
) -> RunOutcome {
    multistart::run_isolated(problem, run, settings, file_cost_terms(problem))
}

/// What an [`Executor`] is handed: when to stop starting runs, and where to report them.
pub struct RunControl<'a> {
    /// The problem's object count (the start report of a failed run has one entry each).
    objects: usize,
    total: usize,
    deadline: Option<Instant>,
    stop: Option<Arc<AtomicBool>>,
    observer: Option<&'a mut dyn DesignObserver>,
    best: f64,
    outcomes: Vec<RunOutcome>,
}

impl<'a> RunControl<'a> {
    pub(super) fn new(
        problem: &GraspProblem,
        total: usize,
        deadline: Option<Instant>,
        stop: Option<Arc<AtomicBool>>,
        observer: Option<&'a mut dyn DesignObserver>,
    ) -> Self {
        Self {
            objects: problem.objects.len(),
            total,
            deadline,
            stop,
            observer,
            best: f64::INFINITY,
            outcomes: Vec::with_capacity(total),
        }
    }

    /// True once the stop flag is set or the time limit has passed: start no new run (the
    /// runs under way finish and are reported).
    pub fn should_stop(&self) -> bool {
        self.stop.as_ref().is_some_and(|f| f.load(Ordering::SeqCst))
            || self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Records a finished run and tells the observer.
    pub fn report(&mut self, outcome: RunOutcome) {
        if outcome.is_usable() {
            self.best = self.best.min(outcome.cost.unwrap_or(f64::INFINITY));
        }
        let progress = DesignProgress {
            done: self.outcomes.len() + 1,
            total: self.total,
            best_cost: self.best.is_finite().then_some(self.best),
        };
        if let Some(o) = self.observer.as_deref_mut() {
            o.run_finished(&outcome, &progress);
        }
        self.outcomes.push(outcome);
    }

    /// Records run `run` as failed for `why` (a worker that died, a transport error).
    pub fn report_failed(&mut self, run: usize, why: impl Into<String>) {
        let mut o = RunOutcome::failed_without_problem(run, why);
        o.start.attempts = vec![0; self.objects];
        self.report(o);
    }

    pub(super) fn into_outcomes(self) -> Vec<RunOutcome> {
        self.outcomes
    }
}
