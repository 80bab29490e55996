//! The start loop of [`super::solve_problem`]: the default start candidates, ranked once
//! ([`crate::contact::guess::ranked_starts`]), each solved in turn until one finds a feasible
//! point.
//!
//! With a constant cost (Eq. 2.3a), every start but the last one tried is watched
//! ([`Watch`]): when Ipopt's primal infeasibility has not halved over [`PATIENCE`] consecutive
//! iterations (counted over every Ipopt run of that start's solve) and has never come within
//! the tolerance, the start is abandoned for the next ranked one, within the same
//! `max_iterations` (deterministic: iterations, not seconds). The watch sees the NLP's rows,
//! not the exact check: a watched start whose written point passes the exact check is solved
//! again unwatched. When no start found a feasible point, the abandoned starts are run again,
//! unwatched, in their ranked order, with the iterations left: abandoning only reorders the
//! work. A start that stalls far from feasibility seldom recovers: on the generated family
//! (2026-12-17) roll seed 3 (constant cost) was still at 0.29 after 158 iterations from its
//! first start (0.32 at the start); watched, it is `solved` after 200 iterations in all.
//!
//! With a cost the starts run unwatched: then the first feasible point is not the answer, and
//! watching every cost (measured the same day) gained roll seed 3 but lost roll seed 1 (motion
//! cost: the third start ended `feasible` at the iteration cap, where unwatched its second
//! start solved after 295 iterations) and rock seed 20 (proximity: `feasible` after 857
//! iterations from its second start, where its first solved in 160).

use std::time::Instant;

use super::solve_from;
use crate::contact::costs::CostFunction;
use crate::contact::problem::{ContactProblem, CostKind};
use crate::contact::{ContactError, ContactOutcome, SolveOptions};
use crate::geometry::Pose;
use crate::nlp::{IpoptStatus, IterationInfo, Observer, ObserverAction, StopRule, Termination};

/// The most default start candidates tried (the first included).
pub(super) const MAX_STARTS: usize = 3;

/// Iterations without the best primal infeasibility halving after which a watched start is
/// abandoned (module docs).
pub(super) const PATIENCE: usize = 50;

/// The factor by which the best primal infeasibility must fall to count as progress.
const PROGRESS: f64 = 0.5;

/// Watches one start's solve for progress to feasibility (module docs), passing every
/// iteration on to the caller's observer first.
pub(super) struct Watch<'a, 'o> {
    inner: Option<&'a mut (dyn Observer + 'o)>,
    tol: f64,
    /// The least primal infeasibility seen.
    least: f64,
    /// The primal infeasibility at the last progress.
    mark: f64,
    /// Iterations since the last progress.
    since: usize,
    /// The watch stopped the solve (not the caller's observer).
    pub(super) gave_up: bool,
}

impl<'a, 'o> Watch<'a, 'o> {
    pub(super) fn new(inner: Option<&'a mut (dyn Observer + 'o)>, tol: f64) -> Self {
        Self {
            inner,
            tol,
            least: f64::INFINITY,
            mark: f64::INFINITY,
            since: 0,
            gave_up: false,
        }
    }
}

impl Observer for Watch<'_, '_> {
    fn on_iteration(&mut self, info: &IterationInfo) -> ObserverAction {
        if let Some(o) = self.inner.as_deref_mut() {
            if o.on_iteration(info) == ObserverAction::Stop {
                return ObserverAction::Stop;
            }
        }
        // Ipopt's `inf_pr` is in its gradient-scaled units, which only shrink the rows
        // (`nlp_scaling_max_gradient`): within the tolerance there means near feasibility.
        if self.least <= self.tol {
            return ObserverAction::Continue;
        }
        self.least = self.least.min(info.inf_pr);
        // Progress: below `PROGRESS` times the value at the last progress.
        if info.inf_pr < PROGRESS * self.mark || self.mark.is_infinite() {
            self.mark = info.inf_pr;
            self.since = 0;
        } else {
            self.since += 1;
        }
        if self.least > self.tol && self.since >= PATIENCE {
            self.gave_up = true;
            return ObserverAction::Stop;
        }
        ObserverAction::Continue
    }
}

/// One start's solve: `from` with `poses` as its initial guess and `iterations` left,
/// watched when `watched`. Returns the outcome and whether the watch abandoned it.
fn solve_start<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    extra: &[(f64, &dyn CostFunction)],
    observer: Option<&mut (dyn Observer + 'o)>,
    (poses, iterations, watched): (&[Pose], usize, bool),
) -> Result<(ContactOutcome, bool), ContactError> {
    let mut from = problem.clone();
    from.solver.initial_guess = Some(poses.to_vec());
    from.solver.max_iterations = iterations;
    if !watched {
        return Ok((solve_from(&from, options, extra.to_vec(), observer)?, false));
    }
    let mut watch = Watch::new(observer, problem.solver.tolerance);
    let outcome = solve_from(&from, options, extra.to_vec(), Some(&mut watch))?;
    Ok((outcome, watch.gave_up))
}

/// See [`super::solve_problem`] and the module docs.
pub(super) fn solve_problem<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    extra: Vec<(f64, &dyn CostFunction)>,
    mut observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<ContactOutcome, ContactError> {
    let started = Instant::now();
    let tol = problem.solver.tolerance;
    let budget = problem.solver.max_iterations;
    // The ranking once; every start's solve is given its poses (no second ranking).
    let starts = match problem.solver.initial_guess {
        Some(_) => None,
        None => crate::contact::guess::ranked_starts(problem),
    };
    let Some(mut starts) = starts else {
        return solve_from(problem, options, extra, observer);
    };
    starts.truncate(MAX_STARTS);
    let feasible = |o: &ContactOutcome| o.solution.max_violation <= tol;
    // Only a constant cost (Eq. 2.3a) is watched: then the first feasible point of any start is
    // the answer. With a cost, a later start can end at a point that is only `feasible` where
    // the watched one would have converged (module docs).
    let constant_cost = extra.is_empty()
        && problem
            .cost
            .iter()
            .all(|t| t.weight == 0.0 || matches!(t.kind, CostKind::Constant));
    let mut used = 0usize;
    // The outcome kept, and whether its start was abandoned.
    let mut best: Option<(ContactOutcome, bool)> = None;
    let mut abandoned: Vec<usize> = Vec::new();
    let mut stopped = false;
    for (j, poses) in starts.iter().enumerate() {
        let watched = constant_cost && j + 1 < starts.len();
        let (mut next, mut gave_up) = solve_start(
            problem,
            options,
            &extra,
            observer.as_deref_mut(),
            (poses, budget - used, watched),
        )?;
        used += next.solution.iterations;
        if gave_up && feasible(&next) && used < budget {
            // The watch sees the NLP's rows, not the exact check: with `J_d` the epigraph rows
            // can stay violated at points that pass it. A start that found a feasible point is
            // solved again, unwatched, as it would have been.
            next = solve_start(
                problem,
                options,
                &extra,
                observer.as_deref_mut(),
                (poses, budget - used, false),
            )?
            .0;
            used += next.solution.iterations;
            gave_up = false;
        }
        if gave_up {
            abandoned.push(j);
        }
        stopped = !gave_up && next.solution.status.is_stop() || options.stop.cause().is_some();
        keep(&mut best, next, gave_up, stopped);
        let kept = &best.as_ref().expect("kept above").0;
        if feasible(kept) || stopped || used >= budget {
            break;
        }
    }
    // No start found a feasible point: the abandoned ones run again, unwatched, in their
    // ranked order, until one finds a feasible point.
    for j in abandoned {
        let found = best.as_ref().is_some_and(|(o, _)| feasible(o));
        if found || stopped || used >= budget {
            break;
        }
        let (next, _) = solve_start(
            problem,
            options,
            &extra,
            observer.as_deref_mut(),
            (&starts[j], budget - used, false),
        )?;
        used += next.solution.iterations;
        stopped = next.solution.status.is_stop() || options.stop.cause().is_some();
        keep(&mut best, next, false, stopped);
    }
    let (mut best, gave_up) = best.expect("at least one start was solved");
    if gave_up {
        // Abandoned by the watch, not stopped by the caller: the status says so.
        let rule = Termination::by(StopRule::Plateau, IpoptStatus::UserRequestedStop);
        best.solution.conclude(rule, tol, false);
    }
    best.solution.iterations = used;
    best.solution.seconds = started.elapsed().as_secs_f64();
    Ok(best)
}

/// Keeps `next` in `best` when it has the smaller violation (NaN, an unchecked point, is never
/// smaller); a stop during `next` gives its status and rule to the outcome kept.
fn keep(
    best: &mut Option<(ContactOutcome, bool)>,
    next: ContactOutcome,
    gave_up: bool,
    stopped: bool,
) {
    let Some((b, b_gave_up)) = best.as_mut() else {
        *best = Some((next, gave_up));
        return;
    };
    let (v, w) = (next.solution.max_violation, b.solution.max_violation);
    if v < w || w.is_nan() && !v.is_nan() {
        *best = Some((next, gave_up));
    } else if stopped {
        // The point of an earlier start is kept, but the solve as a whole was stopped: its
        // status and rule say so, not how that earlier start had ended.
        b.solution.status = next.solution.status;
        b.solution.termination = next.solution.termination;
        b.solution.reason = next.solution.reason;
        *b_gave_up = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(iteration: usize, inf_pr: f64) -> IterationInfo {
        IterationInfo {
            iteration,
            objective: 0.0,
            inf_pr,
            inf_du: 1.0,
            mu: 0.1,
            d_norm: 1.0,
            alpha_pr: 1.0,
            alpha_du: 1.0,
            ls_trials: 1,
            restoration: false,
        }
    }

    /// The iteration (1-based) at which the watch stops, if it does within `inf_pr`.
    fn stops_at(inf_pr: impl Iterator<Item = f64>, tol: f64) -> Option<usize> {
        let mut w = Watch::new(None, tol);
        for (i, v) in inf_pr.enumerate() {
            if w.on_iteration(&info(i, v)) == ObserverAction::Stop {
                assert!(w.gave_up);
                return Some(i + 1);
            }
        }
        assert!(!w.gave_up);
        None
    }

    #[test]
    fn a_start_stuck_far_from_feasibility_is_abandoned_after_the_patience() {
        // 0.32 then a slow drift to 0.29 (roll seed 3's first start): no halving.
        let stuck = (0..200).map(|i| 0.32 - 0.0002 * i as f64);
        assert_eq!(stops_at(stuck, 1e-8), Some(PATIENCE + 1));
    }

    #[test]
    fn steady_progress_or_feasibility_keeps_a_start() {
        // Halving every 40 iterations: always within the patience.
        let steady = (0..400).map(|i| 2f64.powf(-(i as f64) / 40.0));
        assert_eq!(stops_at(steady, 1e-20), None);
        // Within the tolerance once: the watch never stops it after, however long it stalls.
        let reached = (0..10)
            .map(|i| 10f64.powi(-i))
            .chain(std::iter::repeat_n(1.0, 200));
        assert_eq!(stops_at(reached, 1e-8), None);
    }

    #[test]
    fn the_callers_stop_passes_through_and_is_not_a_give_up() {
        let mut calls = 0;
        let mut caller = |_: &IterationInfo| {
            calls += 1;
            if calls == 3 {
                ObserverAction::Stop
            } else {
                ObserverAction::Continue
            }
        };
        let mut w = Watch::new(Some(&mut caller), 1e-8);
        assert_eq!(w.on_iteration(&info(0, 1.0)), ObserverAction::Continue);
        assert_eq!(w.on_iteration(&info(1, 1.0)), ObserverAction::Continue);
        assert_eq!(w.on_iteration(&info(2, 1.0)), ObserverAction::Stop);
        assert!(!w.gave_up);
    }
}
