//! The size of a contact NLP, estimated from the problem before anything that grows with it is
//! allocated, the limits it is refused past, and the stop check polled while it is built.
//!
//! The estimate is an upper bound of the first constraint-generation round in the pair form
//! (`crate::contact::pairs`): at most `2 PAIRS_PER_POINT + 1` pair rows per contact point,
//! the continuity rows (Eq. 2.1, `2 N_c` per step), the rate rows, and the Jacobian and
//! Hessian non-zeros those rows can have (each pair or continuity row depends on two poses).
//! The KKT matrix Ipopt factorizes has `n + m + nnz(J) + nnz(H)` non-zeros. Choosing the pairs
//! tests every (contact point, member) pair once, `(N_t + 1) N_c` points against
//! `(N_t + 1) (1 + N_obs)` members: that count is the set-up time that grows as `N_t^2`.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use crate::contact::pairs::PAIRS_PER_POINT;
use crate::contact::problem::{ContactProblem, CostKind};
use crate::contact::ContactError;

/// The limits a contact NLP is refused past (before it is built).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SizeLimits {
    /// The most non-zeros of the KKT matrix (variables + constraints + Jacobian + Hessian
    /// lower triangle). Default 20 000 000: with the factor's fill on the examples' band
    /// structure about 1 GB (see docs/contact-solver.md, "Scaling in N_t").
    pub max_kkt_nonzeros: usize,
    /// The most (contact point, member) pair tests of one pair selection. Default
    /// 100 000 000: a few seconds per selection, which runs once per round.
    pub max_pair_tests: usize,
}

impl Default for SizeLimits {
    fn default() -> Self {
        Self {
            max_kkt_nonzeros: 20_000_000,
            max_pair_tests: 100_000_000,
        }
    }
}

/// The estimated size of a problem's NLP (upper bounds of the first round).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SizeEstimate {
    /// NLP variables.
    pub variables: usize,
    /// NLP constraints.
    pub constraints: usize,
    /// Jacobian non-zeros.
    pub jacobian_nonzeros: usize,
    /// Hessian non-zeros (lower triangle).
    pub hessian_nonzeros: usize,
    /// `variables + constraints + jacobian_nonzeros + hessian_nonzeros`.
    pub kkt_nonzeros: usize,
    /// Pair tests of one pair selection.
    pub pair_tests: usize,
}

/// The estimate of `problem`'s pair-form NLP (saturating: never overflows).
pub fn estimate(problem: &ContactProblem) -> SizeEstimate {
    let n_t = problem.num_intervals();
    let n_c = problem.num_contacts();
    let d = problem.effector.dofs.count();
    let points = (n_t + 1).saturating_mul(n_c);
    let members = (n_t + 1).saturating_mul(1 + problem.obstacles.len());
    let epigraph = problem
        .cost
        .iter()
        .any(|t| t.weight != 0.0 && matches!(t.kind, CostKind::Proximity));
    let poses = if problem.effector.fix_start {
        n_t
    } else {
        n_t + 1
    };
    let variables = poses
        .saturating_mul(d)
        .saturating_add(n_t.saturating_mul(n_c))
        .saturating_add(if epigraph { points } else { 0 });
    let continuity = n_t.saturating_mul(2 * n_c);
    let pairs = points.saturating_mul(2 * PAIRS_PER_POINT + 1);
    let rates = 2 * n_t;
    let constraints = continuity.saturating_add(pairs).saturating_add(rates);
    // Two poses per row, the continuity row's path length, the pair row's epigraph variable.
    let per_row = 2 * d + 1;
    let jacobian_nonzeros = continuity
        .saturating_add(pairs)
        .saturating_mul(per_row)
        .saturating_add(rates.saturating_mul(2 * d));
    // Each pair and continuity row's block over its two poses (and its path length), lower
    // triangle; the costs add at most one block per step.
    let block = per_row * (per_row + 1) / 2;
    let hessian_nonzeros = continuity
        .saturating_add(pairs)
        .saturating_add(n_t + 1)
        .saturating_mul(block);
    let kkt_nonzeros = variables
        .saturating_add(constraints)
        .saturating_add(jacobian_nonzeros)
        .saturating_add(hessian_nonzeros);
    SizeEstimate {
        variables,
        constraints,
        jacobian_nonzeros,
        hessian_nonzeros,
        kkt_nonzeros,
        pair_tests: points.saturating_mul(members),
    }
}

/// Refuses `problem` when its estimate exceeds `limits`.
///
/// # Errors
/// [`ContactError::TooLarge`] naming the count, its estimate and the limit.
pub fn check(problem: &ContactProblem, limits: &SizeLimits) -> Result<SizeEstimate, ContactError> {
    let e = estimate(problem);
    if e.pair_tests > limits.max_pair_tests {
        return Err(ContactError::TooLarge {
            what: "the (contact point, member) pair tests of one pair selection",
            size: e.pair_tests,
            limit: limits.max_pair_tests,
        });
    }
    if e.kkt_nonzeros > limits.max_kkt_nonzeros {
        return Err(ContactError::TooLarge {
            what: "the KKT matrix's non-zeros",
            size: e.kkt_nonzeros,
            limit: limits.max_kkt_nonzeros,
        });
    }
    Ok(e)
}

/// The union form's size (one row per point, depending on every pose: dense), for the
/// smoothed first solve and the last fallback: its Jacobian non-zeros.
pub(crate) fn union_form_jacobian(problem: &ContactProblem) -> usize {
    let n_t = problem.num_intervals();
    let rows = (n_t + 1)
        .saturating_mul(problem.num_contacts())
        .saturating_mul(1 + usize::from(!problem.obstacles.is_empty()));
    rows.saturating_mul((n_t + 1).saturating_mul(3))
}

/// Refuses the union form (the smoothed first solve, the last fallback) of `problem` when
/// its dense Jacobian exceeds `limits.max_kkt_nonzeros`.
///
/// # Errors
/// [`ContactError::TooLarge`] naming the count and the limit.
pub fn check_union(problem: &ContactProblem, limits: &SizeLimits) -> Result<(), ContactError> {
    let nnz = union_form_jacobian(problem);
    if nnz > limits.max_kkt_nonzeros {
        return Err(ContactError::TooLarge {
            what: "the union form's Jacobian non-zeros",
            size: nnz,
            limit: limits.max_kkt_nonzeros,
        });
    }
    Ok(())
}

/// Where a solve stopped outside Ipopt's iterations.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stopped {
    pub cause: StopCause,
    /// Ipopt iterations before the stop.
    pub iterations: usize,
    /// Rounds completed.
    pub rounds: usize,
    pub started: Instant,
}

/// Why a solve was stopped before or between Ipopt's iterations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopCause {
    /// The stop flag was set (Ctrl-C, SIGTERM).
    Interrupted,
    /// The deadline passed.
    TimeLimit,
}

/// A stop flag and a deadline, polled while the NLP is built and its pairs chosen (Ipopt's
/// own iterations are watched by the [`crate::nlp::Observer`]). The default never stops.
#[derive(Debug, Clone, Default)]
pub struct StopCheck {
    /// Set from elsewhere (a signal handler) to stop.
    pub flag: Option<Arc<AtomicBool>>,
    /// Stop once this instant has passed.
    pub deadline: Option<Instant>,
}

impl PartialEq for StopCheck {
    fn eq(&self, other: &Self) -> bool {
        let same = match (&self.flag, &other.flag) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        same && self.deadline == other.deadline
    }
}

impl StopCheck {
    /// Why to stop now, if so.
    pub(crate) fn cause(&self) -> Option<StopCause> {
        if self.flag.as_ref().is_some_and(|f| f.load(Ordering::SeqCst)) {
            Some(StopCause::Interrupted)
        } else if self.deadline.is_some_and(|d| Instant::now() >= d) {
            Some(StopCause::TimeLimit)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::samples;

    #[test]
    fn the_estimate_grows_linearly_but_the_tests_quadratically() {
        let a = estimate(&samples::square_slide(100));
        let b = estimate(&samples::square_slide(1000));
        let ratio = b.kkt_nonzeros as f64 / a.kkt_nonzeros as f64;
        assert!((9.0..11.0).contains(&ratio), "{ratio}");
        assert_eq!(a.pair_tests, 101 * 2 * 101);
        assert_eq!(b.pair_tests, 1001 * 2 * 1001);
    }

    #[test]
    fn a_problem_past_a_limit_is_refused_with_its_size() {
        let p = samples::square_slide(200);
        let e = estimate(&p);
        assert!(check(&p, &SizeLimits::default()).is_ok());
        let limits = SizeLimits {
            max_kkt_nonzeros: e.kkt_nonzeros - 1,
            ..SizeLimits::default()
        };
        match check(&p, &limits) {
            Err(ContactError::TooLarge { size, limit, .. }) => {
                assert_eq!((size, limit), (e.kkt_nonzeros, e.kkt_nonzeros - 1));
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_stop_check_sees_the_flag_and_the_deadline() {
        let flag = Arc::new(AtomicBool::new(false));
        let s = StopCheck {
            flag: Some(flag.clone()),
            deadline: None,
        };
        assert_eq!(s.cause(), None);
        flag.store(true, Ordering::SeqCst);
        assert_eq!(s.cause(), Some(StopCause::Interrupted));
        let t = StopCheck {
            flag: None,
            deadline: Some(Instant::now()),
        };
        assert_eq!(t.cause(), Some(StopCause::TimeLimit));
        assert_eq!(StopCheck::default().cause(), None);
    }
}
