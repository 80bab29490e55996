//! The re-solve of a run's point with the grasp QPs' active sets held
//! ([`GraspSettings::hold_active_set`]).
//!
//! A run that stops without meeting Ipopt's tolerance mostly stops where the grasp QP (3.1)/(3.5)
//! changes its active set along Ipopt's path: a friction cone (3.1f) of some contact becomes
//! active or free, the envelope gradient of the metric (3.2) jumps, and the quasi-Newton
//! line searches stall. From the run's point, Ipopt solves Problem (3.4) once more with every
//! QP's active set at that point held ([`GraspNlp::hold_active_sets`]): the cost is then smooth
//! (`crate::grasp::qp`'s `fixed` module). Its answer counts only when it is a converged point of
//! Problem (3.4) itself:
//!
//! 1. Ipopt ends with `Solve_Succeeded` on the held problem (its tolerance met, no stall rule);
//! 2. at that point each QP solved there has the held active set ([`GraspNlp::active_sets`])
//!    and the cost of (3.4) and its gradient, by the QPs themselves, agree with the held ones
//!    (to `1e-7`, relative): Ipopt's tolerance on the held problem is then its tolerance on
//!    (3.4) (the same rows, the same multipliers);
//! 3. the cost of (3.4) there, by the QPs themselves, is not dearer than the run's point (by
//!    more than `margin`, relative) and the rows meet the constraint tolerance.
//!
//! Anything else keeps the run's own point and status.

use super::run::solver_options;
use crate::grasp::nlp::{GraspNlp, GraspSettings};
use crate::nlp::stall::{StallDetector, StallSettings};
use crate::nlp::{IpoptStatus, NlpProblem, SolveResult, Solver};

/// Relative agreement of the held cost and gradient with those of the QPs themselves at the
/// answer (the QPs' own tolerances are `1e-10`).
const SAME_TOLERANCE: f64 = 1e-7;

/// Iteration limit of the held re-solve (it starts at a point the run has already brought
/// near a stationary point).
const HELD_MAX_ITERATIONS: usize = 150;

/// A converged point of Problem (3.4) found by the held re-solve.
#[derive(Debug)]
pub(super) struct Polished {
    /// The point, inside the variable bounds.
    pub x: Vec<f64>,
    /// Its cost by the QPs themselves.
    pub cost: f64,
    /// Its largest violation of Eq. (3.3).
    pub max_violation: f64,
    /// Ipopt's result on the held problem (multipliers for the residuals).
    pub result: SolveResult,
}

/// The held re-solve from `x` (cost `cost`), or `None` when its answer does not pass the three
/// tests of the module docs. `nlp` is left on the QPs themselves with its start restored; with
/// the rows per other object when the answer is taken (the rows Ipopt's multipliers belong to),
/// with the settings' rows when not.
pub(super) fn polish(
    nlp: &mut GraspNlp<'_>,
    settings: &GraspSettings,
    x: &[f64],
    cost: f64,
    margin: f64,
) -> Option<Polished> {
    let held = nlp.active_sets(x)?;
    let mut start = vec![0.0; x.len()];
    nlp.initial_point(&mut start);
    nlp.hold_active_sets(Some(held.clone()), x);
    // The rows per other object: the union's row switches members where several sweeps are
    // near a contact ([`GraspSettings::member_rows`]); the same feasible set.
    nlp.set_member_rows(true);
    let answer = held_solve(nlp, settings).and_then(|(mut p, result)| {
        let n = p.len();
        let (mut lower, mut upper) = (vec![0.0; n], vec![0.0; n]);
        nlp.variable_bounds(&mut lower, &mut upper);
        for ((v, lo), hi) in p.iter_mut().zip(&lower).zip(&upper) {
            *v = v.clamp(*lo, *hi);
        }
        let mut grad = vec![0.0; n];
        let held_cost = nlp.objective(&p).ok()?;
        nlp.gradient(&p, &mut grad).ok()?;
        Some((p, result, held_cost, grad))
    });
    nlp.hold_active_sets(None, &start);
    let accepted = answer.and_then(|(p, result, held_cost, held_grad)| {
        // Test 2: the QPs themselves at `p` have the held active sets, the held cost and its
        // gradient.
        if nlp.active_sets(&p)? != held {
            return None;
        }
        let new_cost = nlp.objective(&p).ok().filter(|c| c.is_finite())?;
        let mut grad = vec![0.0; p.len()];
        nlp.gradient(&p, &mut grad).ok()?;
        let scale = held_grad.iter().fold(1.0_f64, |m, g| m.max(g.abs()));
        let same_gradient = grad
            .iter()
            .zip(&held_grad)
            .all(|(a, b)| (a - b).abs() <= SAME_TOLERANCE * scale);
        let same_cost = (new_cost - held_cost).abs() <= SAME_TOLERANCE * held_cost.abs().max(1.0);
        // Test 3.
        let max_violation = nlp.max_violation(&p);
        let cheap_enough = new_cost - cost <= margin * cost.abs().max(1.0);
        (same_gradient
            && same_cost
            && cheap_enough
            && max_violation <= settings.constraint_tolerance)
            .then_some(Polished {
                x: p,
                cost: new_cost,
                max_violation,
                result,
            })
    });
    if accepted.is_none() {
        nlp.set_member_rows(settings.member_rows);
    }
    accepted
}

/// Ipopt on the held problem from its start; the last iterate when Ipopt met its tolerance.
fn held_solve(nlp: &mut GraspNlp<'_>, settings: &GraspSettings) -> Option<(Vec<f64>, SolveResult)> {
    let options = solver_options(settings)
        .max_iterations(HELD_MAX_ITERATIONS)
        // Start at the point: no push away from the bounds, a small barrier parameter.
        .number("bound_push", 1e-9)
        .number("bound_frac", 1e-9)
        .number("mu_init", 1e-6)
        // Only Ipopt's own tolerance counts (module docs, test 1).
        .integer("acceptable_iter", 0);
    let solver = Solver::new(options);
    // No plateau rule: from a point near a stationary one the decrease left is below its
    // threshold; the iteration limit bounds the work.
    let mut stall = StallDetector::new(StallSettings {
        plateau_iterations: 0,
        ..StallSettings::default()
    });
    let result = solver.solve(nlp, Some(&mut stall)).ok()?;
    (result.ipopt_status == IpoptStatus::SolveSucceeded && stall.verdict().is_none())
        .then(|| (result.x.clone(), result))
}
