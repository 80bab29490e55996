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
//! When only test 2's active sets differ (the answer lies on another piece of the metric), the
//! re-solve is repeated from the answer with the active sets found there held, at most
//! [`HELD_ROUNDS`] held solves in all. When test 2 fails because a QP of (3.4) is infeasible
//! at the answer (Ipopt left the region where the held system is the QP's solution), the whole
//! re-solve is repeated with that region's conditions as rows of the held problem
//! ([`GraspSettings::held_validity`], `crate::grasp::nlp`'s `validity`); there a validity row
//! that binds at the answer (its multiplier times its gradient above Ipopt's tolerance: the
//! answer is where that cone row changes its activity, and the multipliers are not those of
//! (3.4)) is held changed in the next held solve, from the answer, and the validity rows'
//! multipliers are dropped from the reported ones. Anything else keeps the run's own point and status, and
//! [`HeldVerdict`] says which test failed.

use serde::{Deserialize, Serialize};

use super::run::solver_options;
use crate::grasp::nlp::{GraspNlp, GraspSettings};
use crate::nlp::stall::{StallDetector, StallSettings};
use crate::nlp::{IpoptStatus, NlpProblem, SolveResult, Solver};

/// Relative agreement of the held cost and gradient with those of the QPs themselves at the
/// answer (the QPs' own tolerances are `1e-10`).
const SAME_TOLERANCE: f64 = 1e-7;

/// Iteration limit of each held solve (it starts at a point the run has already brought near
/// a stationary point).
const HELD_MAX_ITERATIONS: usize = 150;

/// Held solves at most in one re-solve: after one whose answer has other active sets, the next
/// holds those, from that answer.
pub const HELD_ROUNDS: usize = 3;

/// What the held re-solve of a run gave ([`super::RunOutcome::held`]): accepted, or the first
/// test of the module docs that failed. `round` counts held solves from 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "verdict")]
pub enum HeldVerdict {
    /// The answer passed every test and replaced the run's point.
    Accepted {
        /// The held solve that gave it.
        round: usize,
    },
    /// The QPs could not be solved at the run's point itself.
    NoActiveSet {
        /// The object whose QP failed.
        object: usize,
    },
    /// Test 1: Ipopt did not end with `Solve_Succeeded` on the held problem.
    NotConverged {
        /// The held solve.
        round: usize,
        /// Ipopt's status name, or what stopped the solve (a stall rule, a solver error).
        ipopt: String,
    },
    /// Test 2: at the held answer a QP of Problem (3.4) itself is infeasible (or fails): the
    /// held system, which leaves the inactive friction-cone rows out and holds the active ones
    /// as equalities, describes no stable grasp there.
    QpFails {
        /// The held solve.
        round: usize,
        /// The first object whose QP fails.
        object: usize,
    },
    /// Test 2: after the last held solve the QPs' active sets at its answer still differ from
    /// the held ones.
    ActiveSetChanged {
        /// Friction-cone rows (over every QP) whose activity differs.
        rows: usize,
    },
    /// Test 2: after the last held solve some of its validity rows bind
    /// ([`GraspSettings::held_validity`]): the answer lies on the border of the region where
    /// the held metric is `J_G*`, and its multipliers there are not those of Problem (3.4).
    ValidityBinds {
        /// Validity rows whose multiplier is not negligible.
        rows: usize,
    },
    /// Test 2 failed with [`HeldVerdict::QpFails`], and the re-solve repeated with the validity
    /// rows ([`GraspSettings::held_validity`]) failed as this says.
    Guarded {
        /// How the repeat with the validity rows failed.
        then: Box<HeldVerdict>,
    },
    /// Test 2: the active sets agree but the cost or its gradient does not (to `1e-7`).
    Disagrees,
    /// Test 3: the answer is dearer than the run's point (by more than the margin).
    Dearer,
    /// Test 3: the answer violates the rows (3.3) beyond the constraint tolerance.
    Violates,
}

/// The held re-solve of one run: its verdict and the Ipopt iterations of its held solves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HeldReport {
    /// Accepted, or which test failed.
    pub verdict: HeldVerdict,
    /// Ipopt iterations of every held solve (also when rejected).
    pub iterations: usize,
}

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
    /// The held solve that gave it (from 1).
    pub round: usize,
}

/// The held re-solve from `x` (cost `cost`): the point when its answer passes the three tests
/// of the module docs, else which failed; and the Ipopt iterations spent. `nlp` is left on the
/// QPs themselves with its start restored; with the rows per other object when the answer is
/// taken (the rows Ipopt's multipliers belong to), with the settings' rows when not.
pub(super) fn polish(
    nlp: &mut GraspNlp<'_>,
    settings: &GraspSettings,
    x: &[f64],
    cost: f64,
    margin: f64,
) -> (Result<Polished, HeldVerdict>, usize) {
    let held = match nlp.active_sets(x) {
        Ok(h) => h,
        Err(object) => return (Err(HeldVerdict::NoActiveSet { object }), 0),
    };
    let mut start = vec![0.0; x.len()];
    nlp.initial_point(&mut start);
    // The rows per other object: the union's row switches members where several sweeps are
    // near a contact ([`GraspSettings::member_rows`]); the same feasible set.
    nlp.set_member_rows(true);
    let (mut verdict, mut iterations) = held_rounds(nlp, settings, held.clone(), x, cost, margin);
    // Test 2 failed because Ipopt left the region where the held metric is `J_G*`: once more
    // with that region's conditions as rows ([`GraspSettings::held_validity`]).
    if settings.held_validity && matches!(verdict, Err(HeldVerdict::QpFails { .. })) {
        nlp.set_held_validity(true);
        let (v, it) = held_rounds(nlp, settings, held, x, cost, margin);
        nlp.set_held_validity(false);
        verdict = v.map_err(|v| HeldVerdict::Guarded { then: Box::new(v) });
        iterations += it;
    }
    nlp.hold_active_sets(None, &start);
    if verdict.is_err() {
        nlp.set_member_rows(settings.member_rows);
    }
    (verdict, iterations)
}

/// The held solves from `x` with `held` held, re-holding as the module docs say: the answer
/// or the verdict, and the Ipopt iterations spent.
fn held_rounds(
    nlp: &mut GraspNlp<'_>,
    settings: &GraspSettings,
    mut held: Vec<Vec<Vec<bool>>>,
    x: &[f64],
    cost: f64,
    margin: f64,
) -> (Result<Polished, HeldVerdict>, usize) {
    let mut from = x.to_vec();
    let mut iterations = 0;
    let mut verdict = Err(HeldVerdict::ActiveSetChanged { rows: 0 });
    for round in 1..=HELD_ROUNDS {
        let answer = held_round(nlp, settings, &held, &from);
        iterations += answer.iterations;
        let Some((p, result, held_cost, held_grad, binding)) = answer.point else {
            verdict = Err(HeldVerdict::NotConverged {
                round,
                ipopt: answer.stop,
            });
            break;
        };
        // Test 2: the QPs themselves at `p` have the held active sets, the held cost and its
        // gradient.
        let at_answer = match nlp.active_sets(&p) {
            Ok(a) => a,
            Err(object) => {
                verdict = Err(HeldVerdict::QpFails { round, object });
                break;
            }
        };
        if at_answer != held {
            let rows = changed_rows(&at_answer, &held);
            verdict = Err(HeldVerdict::ActiveSetChanged { rows });
            held = at_answer;
            from = p;
            continue;
        }
        // A binding validity row: the answer is where that cone row changes its activity;
        // the next held solve holds it changed, from the answer.
        if !binding.is_empty() {
            verdict = Err(HeldVerdict::ValidityBinds {
                rows: binding.len(),
            });
            for &(k, w, i) in &binding {
                held[k][w][i] = !held[k][w][i];
            }
            from = p;
            continue;
        }
        let answer = Answer {
            round,
            x: p,
            result,
            held_cost,
            held_grad,
        };
        verdict = checked(nlp, settings, answer, cost, margin);
        break;
    }
    (verdict, iterations)
}

/// Friction-cone rows whose activity differs between `a` and `b` (same shapes).
fn changed_rows(a: &[Vec<Vec<bool>>], b: &[Vec<Vec<bool>>]) -> usize {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| x.iter().zip(y).filter(|(u, v)| u != v).count())
        .sum()
}

/// One held solve's answer (inside the variable bounds), Ipopt's result (its multipliers of
/// the rows of Problem (3.4) only), the held cost and gradient there and the binding validity
/// rows; `None` with why not.
struct Round {
    #[allow(clippy::type_complexity)]
    point: Option<(
        Vec<f64>,
        SolveResult,
        f64,
        Vec<f64>,
        Vec<(usize, usize, usize)>,
    )>,
    stop: String,
    iterations: usize,
}

/// The held answer to be checked against the QPs themselves.
struct Answer {
    round: usize,
    x: Vec<f64>,
    result: SolveResult,
    held_cost: f64,
    held_grad: Vec<f64>,
}

/// One held solve from `from` with `held` held ([`Round`]); `nlp` is left on the QPs
/// themselves.
fn held_round(
    nlp: &mut GraspNlp<'_>,
    settings: &GraspSettings,
    held: &[Vec<Vec<bool>>],
    from: &[f64],
) -> Round {
    nlp.hold_active_sets(Some(held.to_vec()), from);
    let round = match held_solve(nlp, settings) {
        Ok(mut result) => {
            let mut p = result.x.clone();
            let n = p.len();
            let (mut lower, mut upper) = (vec![0.0; n], vec![0.0; n]);
            nlp.variable_bounds(&mut lower, &mut upper);
            for ((v, lo), hi) in p.iter_mut().zip(&lower).zip(&upper) {
                *v = v.clamp(*lo, *hi);
            }
            let mut grad = vec![0.0; n];
            let iterations = result.iterations;
            let value = nlp
                .objective(&p)
                .and_then(|c| nlp.gradient(&p, &mut grad).map(|()| c));
            let binding = nlp.binding_validity_rows(&p, &result.lambda, settings.tolerance);
            // Ipopt's multipliers of the validity rows are not multipliers of (3.4).
            let base = result.lambda.len() - nlp.validity_rows();
            result.lambda.truncate(base);
            match value.and_then(|c| binding.map(|b| (c, b))) {
                Ok((c, binding)) => Round {
                    point: Some((p, result, c, grad, binding)),
                    stop: String::new(),
                    iterations,
                },
                Err(e) => Round {
                    point: None,
                    stop: format!("the held cost fails at the answer: {e}"),
                    iterations,
                },
            }
        }
        Err((stop, iterations)) => Round {
            point: None,
            stop,
            iterations,
        },
    };
    nlp.hold_active_sets(None, from);
    round
}

/// Tests 2 (cost and gradient) and 3 at the answer, whose QPs have the held active sets;
/// `nlp` on the QPs themselves.
fn checked(
    nlp: &mut GraspNlp<'_>,
    settings: &GraspSettings,
    answer: Answer,
    cost: f64,
    margin: f64,
) -> Result<Polished, HeldVerdict> {
    let p = answer.x;
    let new_cost = nlp
        .objective(&p)
        .ok()
        .filter(|c| c.is_finite())
        .ok_or(HeldVerdict::Disagrees)?;
    let mut grad = vec![0.0; p.len()];
    nlp.gradient(&p, &mut grad)
        .map_err(|_| HeldVerdict::Disagrees)?;
    let scale = answer.held_grad.iter().fold(1.0_f64, |m, g| m.max(g.abs()));
    let same_gradient = grad
        .iter()
        .zip(&answer.held_grad)
        .all(|(a, b)| (a - b).abs() <= SAME_TOLERANCE * scale);
    let same_cost =
        (new_cost - answer.held_cost).abs() <= SAME_TOLERANCE * answer.held_cost.abs().max(1.0);
    if !(same_gradient && same_cost) {
        return Err(HeldVerdict::Disagrees);
    }
    // Test 3.
    if new_cost - cost > margin * cost.abs().max(1.0) {
        return Err(HeldVerdict::Dearer);
    }
    let max_violation = nlp.max_violation(&p);
    if max_violation > settings.constraint_tolerance || max_violation.is_nan() {
        return Err(HeldVerdict::Violates);
    }
    Ok(Polished {
        x: p,
        cost: new_cost,
        max_violation,
        result: answer.result,
        round: answer.round,
    })
}

/// Ipopt on the held problem from its start: its result when Ipopt met its tolerance, else
/// what stopped it and the iterations spent.
fn held_solve(
    nlp: &mut GraspNlp<'_>,
    settings: &GraspSettings,
) -> Result<SolveResult, (String, usize)> {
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
    let result = solver
        .solve(nlp, Some(&mut stall))
        .map_err(|e| (format!("the solver stopped: {e}"), 0))?;
    if let Some(v) = stall.verdict() {
        return Err((format!("stall rule {v:?}"), result.iterations));
    }
    if result.ipopt_status != IpoptStatus::SolveSucceeded {
        return Err((result.ipopt_status.name().to_owned(), result.iterations));
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changed_rows_counts_every_row_whose_activity_differs() {
        let a = vec![
            vec![vec![true, false, true]],
            vec![vec![false], vec![true, true]],
        ];
        let mut b = a.clone();
        assert_eq!(changed_rows(&a, &b), 0);
        b[0][0][1] = true;
        b[1][1][0] = false;
        b[1][1][1] = false;
        assert_eq!(changed_rows(&a, &b), 3);
    }

    #[test]
    fn a_verdict_survives_the_workers_json() {
        for v in [
            HeldVerdict::Accepted { round: 3 },
            HeldVerdict::QpFails {
                round: 1,
                object: 2,
            },
            HeldVerdict::NotConverged {
                round: 2,
                ipopt: "Maximum_Iterations_Exceeded".into(),
            },
            HeldVerdict::Dearer,
            HeldVerdict::Guarded {
                then: Box::new(HeldVerdict::ValidityBinds { rows: 2 }),
            },
        ] {
            let report = HeldReport {
                verdict: v,
                iterations: 17,
            };
            let text = serde_json::to_string(&report).unwrap();
            let back: HeldReport = serde_json::from_str(&text).unwrap();
            assert_eq!(back, report);
        }
    }
}
