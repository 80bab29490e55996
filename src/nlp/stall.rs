//! An [`Observer`] that ends solves which no longer make progress: the line search has stopped
//! moving the iterate, or the best feasible cost has stopped improving.
//!
//! On non-smooth NLPs (signed distances on ridges, QP values near infeasibility) Ipopt can get
//! caught against a wall of failed evaluations: every trial point along the search direction
//! fails or is rejected, the step is halved down to `1e-17`, and the next iteration does the
//! same. Each such iteration costs dozens of evaluations and moves nothing, and Ipopt's own
//! tiny-step test (relative to the step *direction*) does not see it. Measured on the
//! non-convex grasp example: a run stuck in the restoration phase did 47 line-search trials per
//! iteration for 480 iterations. [`StallDetector`] stops such a solve after a few iterations;
//! the caller reports it as not converged ([`Stall::NoStep`]).
//!
//! The second pattern is a zigzag across a kink: at a solution where a contact sits in a
//! concave corner of another object's swept outline, the signed distance is the minimum of two
//! smooth functions, its linearization flips from one iteration to the next, and the iterates
//! alternate between the two sides (measured: the cost alternating between 5.309 and 5.356 and
//! the violation between 1e-2 and 4e-5 for 480 iterations) while Ipopt's dual infeasibility
//! never falls. The detector keeps the iterates' (objective, primal infeasibility) pairs and
//! asks, at every iteration, whether the last [`StallSettings::plateau_iterations`] iterations
//! made *progress* over all the iterations before them: whether one of the recent pairs is not
//! dominated by an older pair, with margins (an older pair dominates `(f, h)` when its
//! objective is at most `f + plateau_relative max(1, |f|)` and its infeasibility at most
//! `2 h + 1e-9`), or the best feasible cost fell by more than the same relative margin. A
//! zigzag repeats dominated pairs; a converging run keeps lowering the cost or the
//! infeasibility over any window (a steady decrease of the infeasibility by 0.7 per iteration
//! lowers it by far more than the factor 2 over the window, even while the cost rises). When a
//! window without progress ends and the NLP has evaluated a feasible point (reported through a
//! [`BestFeasible`] handle), the detector stops with [`Stall::Plateau`]; the caller takes the
//! cheapest feasible point as the answer and checks it.
//!
//! `inf_pr` is what Ipopt 3.11 passes to the intermediate callback: the max-norm of the
//! constraint residual in Ipopt's internal (gradient-scaled) units. The scaling is fixed for the
//! whole solve, so the factor-2 comparison does not depend on it; only the `1e-9` floor is in
//! scaled units. Feasibility itself is the NLP's business ([`BestFeasible`]).
//!
//! ```
//! use effopt::nlp::stall::{Stall, StallDetector, StallSettings};
//! use effopt::nlp::{IterationInfo, Observer, ObserverAction};
//! let mut detector = StallDetector::new(StallSettings { iterations: 2, ..Default::default() });
//! let stuck = IterationInfo {
//!     iteration: 1, objective: 1.0, inf_pr: 1e-2, inf_du: 1.0, mu: 0.1, d_norm: 1.0,
//!     alpha_pr: 1e-16, alpha_du: 1e-3, ls_trials: 40, restoration: true,
//! };
//! assert_eq!(detector.on_iteration(&stuck), ObserverAction::Continue);
//! assert_eq!(detector.on_iteration(&stuck), ObserverAction::Stop);
//! assert_eq!(detector.verdict(), Some(Stall::NoStep));
//! ```

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use crate::nlp::solver::{IterationInfo, Observer, ObserverAction};

/// A shared record of the cheapest cost seen at a feasible point: the NLP's evaluations
/// [`offer`](BestFeasible::offer) costs, a [`StallDetector`] reads them. Cloning shares the
/// record. Starts at `+inf`.
#[derive(Debug, Clone)]
pub struct BestFeasible(Arc<AtomicU64>);

impl Default for BestFeasible {
    fn default() -> Self {
        Self::new()
    }
}

impl BestFeasible {
    /// An empty record (`+inf`).
    pub fn new() -> Self {
        Self(Arc::new(AtomicU64::new(f64::INFINITY.to_bits())))
    }

    /// Records `cost` if it is lower than the best so far (NaN is ignored).
    pub fn offer(&self, cost: f64) {
        if cost < self.get() {
            self.0.store(cost.to_bits(), Ordering::Relaxed);
        }
    }

    /// The best cost so far (`+inf` before any).
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// Why a [`StallDetector`] stopped a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stall {
    /// The primal step stayed below [`StallSettings::min_step`]: the line search is stuck.
    NoStep,
    /// A window of iterations made no progress over the earlier ones while a feasible point
    /// was known (module docs).
    Plateau,
}

/// When a solve counts as stalled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallSettings {
    /// A primal step size `alpha_pr` below this counts as no step. Default `1e-8`: a normal
    /// line search rarely goes below `1e-4` (a dozen halvings); `1e-8` is 27 halvings.
    pub min_step: f64,
    /// Consecutive no-step iterations after which the solve is stopped. Default `10`. `0`
    /// turns the no-step test off.
    pub iterations: usize,
    /// The window of the plateau test (module docs): the solve stops when this many iterations
    /// made no progress over all earlier ones and a feasible point is known (only with a
    /// [`BestFeasible`] handle). Default `30`. `0` turns the plateau test off.
    pub plateau_iterations: usize,
    /// Relative decrease (of `max(1, |f|)`) of the objective, or of the best feasible cost,
    /// that counts as progress. Default `1e-4`.
    pub plateau_relative: f64,
}

impl Default for StallSettings {
    fn default() -> Self {
        Self {
            min_step: 1e-8,
            iterations: 10,
            plateau_iterations: 30,
            plateau_relative: 1e-4,
        }
    }
}

/// Stops a solve after [`StallSettings::iterations`] consecutive iterations whose primal step
/// is below [`StallSettings::min_step`] ([`Stall::NoStep`]), or, given a [`BestFeasible`]
/// handle, after a window of [`StallSettings::plateau_iterations`] iterations without progress
/// ([`Stall::Plateau`]; module docs). It may wrap another observer, which sees every iteration
/// first and whose `Stop` wins.
pub struct StallDetector<'a> {
    settings: StallSettings,
    inner: Option<&'a mut dyn Observer>,
    best: Option<BestFeasible>,
    no_step: usize,
    progress: ProgressWindow,
    verdict: Option<Stall>,
}

/// The plateau test's state: the last window's `(objective, inf_pr, best feasible cost)`, the
/// Pareto front of the `(objective, inf_pr)` pairs older than the window (pruning pairs that
/// another dominates plainly keeps every pair that could dominate with margins), and the best
/// feasible cost when the window began.
#[derive(Debug, Clone)]
struct ProgressWindow {
    recent: VecDeque<(f64, f64, f64)>,
    front: Vec<(f64, f64)>,
    best_before: f64,
}

impl ProgressWindow {
    fn new() -> Self {
        Self {
            recent: VecDeque::new(),
            front: Vec::new(),
            best_before: f64::INFINITY,
        }
    }

    /// Adds an iteration; returns true when a full window has made no progress over the
    /// iterations before it and `best` is finite.
    fn stalled(
        &mut self,
        objective: f64,
        inf_pr: f64,
        best: f64,
        settings: &StallSettings,
    ) -> bool {
        let window = settings.plateau_iterations;
        if window == 0 {
            return false;
        }
        // A NaN never dominates and is never progress.
        let clean = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
        self.recent
            .push_back((clean(objective), clean(inf_pr), best));
        if self.recent.len() <= window {
            return false;
        }
        if let Some((f, h, b)) = self.recent.pop_front() {
            self.best_before = b;
            if !self.front.iter().any(|&(fj, hj)| fj <= f && hj <= h) {
                self.front.retain(|&(fj, hj)| !(f <= fj && h <= hj));
                self.front.push((f, h));
            }
        }
        if !best.is_finite() {
            return false;
        }
        let rel = settings.plateau_relative;
        let before = self.best_before;
        if !before.is_finite() || best < before - rel * before.abs().max(1.0) {
            return false;
        }
        let dominated = |&(f, h, _): &(f64, f64, f64)| {
            let margin = rel * f.abs().max(1.0);
            self.front
                .iter()
                .any(|&(fj, hj)| fj <= f + margin && hj <= 2.0 * h + 1e-9)
        };
        self.recent.iter().all(dominated)
    }
}

impl std::fmt::Debug for StallDetector<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StallDetector")
            .field("settings", &self.settings)
            .field("no_step", &self.no_step)
            .field("verdict", &self.verdict)
            .finish_non_exhaustive()
    }
}

impl<'a> StallDetector<'a> {
    /// A detector with `settings` and no inner observer.
    pub fn new(settings: StallSettings) -> Self {
        Self {
            settings,
            inner: None,
            best: None,
            no_step: 0,
            progress: ProgressWindow::new(),
            verdict: None,
        }
    }

    /// Also stops on a plateau of `best` (module docs).
    pub(crate) fn with_best_feasible(mut self, best: BestFeasible) -> Self {
        self.best = Some(best);
        self
    }

    /// A detector that also passes every iteration to `inner` (progress, time limits).
    pub fn wrapping(settings: StallSettings, inner: &'a mut dyn Observer) -> Self {
        Self {
            inner: Some(inner),
            ..Self::new(settings)
        }
    }

    /// Why this detector stopped the solve, if it did (then the solve's `Interrupted` status
    /// means "stalled", not a user's request).
    pub fn verdict(&self) -> Option<Stall> {
        self.verdict
    }
}

impl Observer for StallDetector<'_> {
    fn on_iteration(&mut self, info: &IterationInfo) -> ObserverAction {
        if let Some(inner) = self.inner.as_mut() {
            if inner.on_iteration(info) == ObserverAction::Stop {
                return ObserverAction::Stop;
            }
        }
        // Iteration 0 reports no step at all (alpha = 0): it is not a stall.
        if info.iteration > 0 && info.alpha_pr < self.settings.min_step {
            self.no_step += 1;
        } else {
            self.no_step = 0;
        }
        if self.settings.iterations > 0 && self.no_step >= self.settings.iterations {
            self.verdict = Some(Stall::NoStep);
            return ObserverAction::Stop;
        }
        if let Some(best) = &self.best {
            let b = best.get();
            if self
                .progress
                .stalled(info.objective, info.inf_pr, b, &self.settings)
            {
                self.verdict = Some(Stall::Plateau);
                return ObserverAction::Stop;
            }
        }
        ObserverAction::Continue
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn info(iteration: usize, alpha_pr: f64) -> IterationInfo {
        IterationInfo {
            iteration,
            objective: 0.0,
            inf_pr: 0.0,
            inf_du: 0.0,
            mu: 0.0,
            d_norm: 0.0,
            alpha_pr,
            alpha_du: 0.0,
            ls_trials: 1,
            restoration: false,
        }
    }

    #[test]
    fn a_real_step_resets_the_count() {
        let mut d = StallDetector::new(StallSettings {
            iterations: 3,
            ..Default::default()
        });
        for (k, a) in [1e-9, 1e-9, 0.5, 1e-9, 1e-9].into_iter().enumerate() {
            assert_eq!(d.on_iteration(&info(k + 1, a)), ObserverAction::Continue);
        }
        assert_eq!(d.verdict(), None);
        assert_eq!(d.on_iteration(&info(6, 1e-12)), ObserverAction::Stop);
        assert_eq!(d.verdict(), Some(Stall::NoStep));
    }

    #[test]
    fn iteration_zero_is_not_a_stall() {
        let mut d = StallDetector::new(StallSettings {
            iterations: 1,
            ..Default::default()
        });
        assert_eq!(d.on_iteration(&info(0, 0.0)), ObserverAction::Continue);
        assert_eq!(d.on_iteration(&info(1, 0.0)), ObserverAction::Stop);
    }

    #[test]
    fn the_inner_observer_sees_every_iteration_and_may_stop() {
        let mut seen = 0;
        let mut inner = |i: &IterationInfo| {
            seen += 1;
            if i.iteration == 2 {
                ObserverAction::Stop
            } else {
                ObserverAction::Continue
            }
        };
        let mut d = StallDetector::wrapping(StallSettings::default(), &mut inner);
        assert_eq!(d.on_iteration(&info(1, 1.0)), ObserverAction::Continue);
        assert_eq!(d.on_iteration(&info(2, 1.0)), ObserverAction::Stop);
        assert_eq!(
            d.verdict(),
            None,
            "a stop by the inner observer is not a stall"
        );
        drop(d);
        assert_eq!(seen, 2);
    }

    fn pair(iteration: usize, objective: f64, inf_pr: f64) -> IterationInfo {
        IterationInfo {
            objective,
            inf_pr,
            ..info(iteration, 1.0)
        }
    }

    /// Feeds `trace` (objective, inf_pr per iteration) with a known feasible cost; returns the
    /// iteration the detector stopped at.
    fn stop_of(trace: impl Iterator<Item = (f64, f64)>, feasible: Option<f64>) -> Option<usize> {
        let best = BestFeasible::new();
        if let Some(c) = feasible {
            best.offer(c);
        }
        let mut d = StallDetector::new(StallSettings::default()).with_best_feasible(best);
        for (k, (f, h)) in trace.enumerate() {
            if d.on_iteration(&pair(k + 1, f, h)) == ObserverAction::Stop {
                assert_eq!(d.verdict(), Some(Stall::Plateau));
                return Some(k + 1);
            }
        }
        None
    }

    #[test]
    fn a_zigzag_across_a_kink_stops() {
        // The measured pattern (module docs): the two sides alternate, with small drifts.
        let trace = (0..500).map(|k| {
            let wobble = 1.0 + 0.1 * ((k % 7) as f64 / 7.0);
            if k % 2 == 0 {
                (5.309 + 1e-3 * wobble, 1.4e-2 * wobble)
            } else {
                (5.317 + 1e-3 * wobble, 4e-5 * wobble)
            }
        });
        let k = stop_of(trace, Some(5.35)).expect("the zigzag never stopped");
        assert!(k <= 70, "stopped only at {k}");
    }

    #[test]
    fn a_run_approaching_from_the_infeasible_side_goes_on() {
        // The cost rises while the infeasibility falls by 0.85 per iteration: progress, even
        // though each iterate is dominated by its predecessor with the factor-2 margin.
        let approach = |k: i32| (5.0 + 1e-3 * f64::from(k), 1e-1 * 0.85f64.powi(k));
        assert_eq!(stop_of((0..100).map(approach), Some(9.0)), None);
        // Once feasible, a rising cost is no progress: the window after it stops the run.
        let then = (0..100)
            .map(approach)
            .chain((100..200).map(|k| (approach(k).0, 0.0)));
        let k = stop_of(then, Some(9.0)).expect("never stopped");
        assert!((101..=140).contains(&k), "stopped at {k}");
    }

    #[test]
    fn cost_decreases_below_the_margin_stop_a_feasible_run() {
        let trace = (0..200).map(|k| (5.0 - 1e-7 * k as f64, 0.0));
        let k = stop_of(trace, Some(5.0)).expect("never stopped");
        assert_eq!(k, 31, "one full window after the first");
    }

    #[test]
    fn real_cost_decreases_go_on() {
        let trace = (0..200).map(|k| (5.0 - 1e-2 * k as f64, 0.0));
        assert_eq!(stop_of(trace, Some(5.0)), None);
    }

    #[test]
    fn without_a_feasible_point_there_is_no_plateau() {
        let trace = (0..200).map(|_| (5.0, 1e-2));
        assert_eq!(stop_of(trace, None), None);
    }

    #[test]
    fn a_falling_best_feasible_cost_is_progress() {
        let best = BestFeasible::new();
        let mut d = StallDetector::new(StallSettings::default()).with_best_feasible(best.clone());
        for k in 1..200 {
            // The iterates repeat, but the NLP keeps finding cheaper feasible trial points.
            best.offer(10.0 - 0.01 * k as f64);
            assert_eq!(
                d.on_iteration(&pair(k, 7.0, 1e-2)),
                ObserverAction::Continue
            );
        }
    }

    #[test]
    fn nan_pairs_are_never_progress() {
        let trace = (0..100).map(|_| (f64::NAN, f64::NAN));
        assert!(stop_of(trace, Some(1.0)).is_some());
    }

    #[test]
    fn best_feasible_keeps_the_minimum_and_ignores_nan() {
        let b = BestFeasible::new();
        assert_eq!(b.get(), f64::INFINITY);
        b.offer(3.0);
        b.offer(5.0);
        b.offer(f64::NAN);
        assert_eq!(b.clone().get(), 3.0);
    }
}
