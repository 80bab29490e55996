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
//! calls an iteration *progress* when no earlier pair dominates it, with margins: none has an
//! objective lower by less than [`StallSettings::plateau_relative`] (relative to
//! `max(1, |f|)`) together with an infeasibility at most twice as large (plus `1e-9`). A
//! zigzag repeats dominated pairs; a converging run keeps adding undominated ones, lowering
//! either the cost or the infeasibility. When no iteration has been progress for
//! [`StallSettings::plateau_iterations`] iterations and the NLP has evaluated a feasible
//! point (reported through a [`BestFeasible`] handle), the detector stops with
//! [`Stall::Plateau`], and the caller takes the cheapest feasible point as the answer.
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
    /// The best feasible cost stopped improving (a [`BestFeasible`] plateau).
    Plateau,
}

/// When a solve counts as stalled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StallSettings {
    /// A primal step size `alpha_pr` below this counts as no step. Default `1e-8`: a normal
    /// line search rarely goes below `1e-4` (a dozen halvings); `1e-8` is 27 halvings.
    pub min_step: f64,
    /// Consecutive no-step iterations after which the solve is stopped. Default `10`.
    pub iterations: usize,
    /// Iterations without progress (module docs) after which the solve is stopped, once a
    /// feasible point is known (only with a [`BestFeasible`] handle). Default `30`.
    pub plateau_iterations: usize,
    /// Relative objective decrease (of `max(1, |f|)`) that counts as progress. Default `1e-4`.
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
/// is below [`StallSettings::min_step`] (module docs). It may wrap another observer, which
/// sees every iteration first and whose `Stop` wins.
pub struct StallDetector<'a> {
    settings: StallSettings,
    inner: Option<&'a mut dyn Observer>,
    best: Option<BestFeasible>,
    no_step: usize,
    /// `(objective, inf_pr)` of every iteration so far.
    history: Vec<(f64, f64)>,
    /// The best feasible cost at the last progress, and that iteration.
    last_progress: (f64, usize),
    verdict: Option<Stall>,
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
            history: Vec::new(),
            last_progress: (f64::INFINITY, 0),
            verdict: None,
        }
    }

    /// Also stops on a plateau of `best` (module docs).
    pub fn with_best_feasible(mut self, best: BestFeasible) -> Self {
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
        if self.no_step >= self.settings.iterations {
            self.verdict = Some(Stall::NoStep);
            return ObserverAction::Stop;
        }
        if let Some(best) = &self.best {
            let b = best.get();
            let (best_then, since) = self.last_progress;
            let rel = self.settings.plateau_relative;
            let (f, h) = (info.objective, info.inf_pr);
            let margin = rel * f.abs().max(1.0);
            let dominated = self
                .history
                .iter()
                .any(|&(fj, hj)| fj <= f + margin && hj <= 2.0 * h + 1e-9);
            let better_feasible = (best_then.is_infinite() && b.is_finite())
                || b < best_then - rel * best_then.abs().max(1.0);
            self.history.push((f, h));
            if !dominated || better_feasible {
                self.last_progress = (b.min(best_then), info.iteration);
            } else if b.is_finite() && info.iteration >= since + self.settings.plateau_iterations {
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

    #[test]
    fn a_plateau_of_the_best_feasible_cost_stops_the_solve() {
        let best = BestFeasible::new();
        let settings = StallSettings {
            plateau_iterations: 5,
            plateau_relative: 1e-3,
            ..Default::default()
        };
        let mut d = StallDetector::new(settings).with_best_feasible(best.clone());
        // No feasible point yet: never a plateau.
        for k in 1..20 {
            assert_eq!(d.on_iteration(&info(k, 1.0)), ObserverAction::Continue);
        }
        best.offer(10.0);
        assert_eq!(d.on_iteration(&info(20, 1.0)), ObserverAction::Continue);
        // Real progress at 23 resets the clock; a 1e-5 improvement at 26 does not.
        for k in 21..28 {
            if k == 23 {
                best.offer(9.0);
            }
            if k == 26 {
                best.offer(9.0 - 1e-5);
            }
            assert_eq!(
                d.on_iteration(&info(k, 1.0)),
                ObserverAction::Continue,
                "{k}"
            );
        }
        assert_eq!(d.on_iteration(&info(28, 1.0)), ObserverAction::Stop);
        assert_eq!(d.verdict(), Some(Stall::Plateau));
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
