//! The outcome of a contact solve: the chosen point's solution, its status and figures.

use std::time::Instant;

use super::round::Context;
use super::{candidate_after_stop, Candidate};
use crate::contact::budget::{self, StopCause};
use crate::contact::costs::CostFunction;
use crate::contact::kinematics::Kinematics;
use crate::contact::nlp::{ContactNlp, NlpSettings};
use crate::contact::problem::{ContactProblem, Parameterization};
use crate::contact::solution::{ContactSolution, UsedParameterization};
use crate::contact::{ContactError, ContactOutcome};
use crate::nlp::{NlpProblem, Residuals, SolveResult, StopRule, Termination};

/// The status of a solve that `options.stop` ended between Ipopt's runs (Ipopt's own stops
/// are the observer's, see the CLI).
pub(super) fn stopped_by(
    solution: &mut ContactSolution,
    cause: StopCause,
    tol: f64,
    best_feasible: bool,
) {
    let rule = match cause {
        StopCause::TimeLimit => StopRule::TimeLimit,
        StopCause::Interrupted => StopRule::Interrupted,
    };
    let termination = Termination {
        rule,
        ..solution.termination.clone()
    };
    solution.conclude(termination, tol, best_feasible);
}

/// The outcome of a solve that a stop ended between Ipopt's runs ([`stopped_outcome`]): for
/// `cause`, else `options.stop`'s, else an interruption, after `iterations` Ipopt iterations
/// and `rounds` rounds.
pub(super) fn stopped_after(
    ctx: &Context<'_, '_>,
    best: Option<Candidate>,
    cause: Option<StopCause>,
    iterations: usize,
    rounds: usize,
    started: Instant,
    parameterization: Parameterization,
) -> Result<ContactOutcome, ContactError> {
    let stop = budget::Stopped {
        cause: cause
            .or_else(|| ctx.options.stop.cause())
            .unwrap_or(StopCause::Interrupted),
        iterations,
        rounds,
        started,
    };
    stopped_outcome(
        ctx.problem,
        ctx.kin,
        ctx.extra.clone(),
        best,
        stop,
        &ctx.options.stop,
        parameterization,
    )
}

/// The outcome of a solve stopped while an NLP was built or a point was checked: the best
/// feasible point seen, else the initial guess, with the exact check when it ends within its
/// grace after the stop (`check`), else unchecked (`max_violation` not known).
fn stopped_outcome(
    problem: &ContactProblem,
    kin: &Kinematics,
    extra: Vec<(f64, &dyn CostFunction)>,
    best: Option<Candidate>,
    stop: budget::Stopped,
    check: &budget::StopCheck,
    parameterization: Parameterization,
) -> Result<ContactOutcome, ContactError> {
    // No pair rows: built in time linear in N_t, only for the initial guess's state.
    let settings = NlpSettings {
        parameterization,
        pairs: Some(Vec::new()),
        ..NlpSettings::default()
    };
    let mut nlp = ContactNlp::new(problem, &settings, extra)?;
    // Only a point that passed the exact check is the "best feasible point"; without one the
    // initial guess is written, feasible or not, and the reason says which by its check.
    let from_best = best.is_some();
    let c = match best {
        Some(b) => b,
        None => {
            let x0 = nlp.initial_x().to_vec();
            candidate_after_stop(&mut nlp, problem, kin, &x0, check)?
        }
    };
    let tol = problem.solver.tolerance;
    let mut solution = ContactSolution::from_state(kin, &c.state);
    solution.objective = c.objective;
    solution.iterations = stop.iterations;
    solution.max_violation = c.max_violation;
    solution.residuals = Residuals::unknown(if from_best {
        "the solve was stopped: the written point is the best feasible one seen"
    } else if c.max_violation.is_nan() {
        "the solve was stopped before any point passed the exact check: the initial guess is \
         written, not checked"
    } else {
        "the solve was stopped before any point passed the exact check: the initial guess is written"
    });
    stopped_by(&mut solution, stop.cause, tol, from_best);
    solution.seconds = stop.started.elapsed().as_secs_f64();
    let (variables, constraints, jacobian_nonzeros) = sizes(&nlp);
    Ok(ContactOutcome {
        solution,
        violations: c.violations,
        parameterization,
        // Ipopt did not run on the stopped round: the stop was requested.
        ipopt_status: crate::nlp::IpoptStatus::UserRequestedStop,
        variables,
        constraints,
        jacobian_nonzeros,
        ipopt_seconds: 0.0,
        callback_seconds: 0.0,
        exact_hessian: false,
        rounds: stop.rounds,
        pairs: 0,
        dropped_continuity: nlp.dropped_continuity_rows(),
        reason: None,
        best_feasible: from_best,
    })
}

/// Variables, constraints and Jacobian non-zeros of an NLP.
pub(super) fn sizes(nlp: &ContactNlp<'_>) -> (usize, usize, usize) {
    (
        nlp.num_variables(),
        nlp.num_constraints(),
        nlp.jacobian_structure().len(),
    )
}

/// The outcome of the chosen candidate.
#[allow(clippy::too_many_arguments)]
pub(super) fn finish(
    problem: &ContactProblem,
    kin: &Kinematics,
    c: Candidate,
    residuals: Residuals,
    result: &SolveResult,
    iterations: usize,
    rounds: usize,
    pairs: usize,
    dropped_continuity: usize,
    exact_hessian: bool,
    parameterization: Parameterization,
    ipopt_seconds: f64,
    callback_seconds: f64,
    started: Instant,
    reason: Option<String>,
    best_feasible: bool,
    sizes: (usize, usize, usize),
) -> ContactOutcome {
    let tol = problem.solver.tolerance;
    let mut solution = ContactSolution::from_state(kin, &c.state);
    solution.objective = c.objective;
    solution.iterations = iterations;
    solution.linear_solver = Some(result.linear_solver);
    solution.max_violation = c.max_violation;
    solution.residuals = residuals;
    solution.parameterization = match parameterization {
        Parameterization::Reduced => Some(UsedParameterization::Reduced),
        Parameterization::Full | Parameterization::Auto => Some(UsedParameterization::Full),
    };
    // The one termination model: `solved` only at Ipopt's own converged iterate within
    // tolerance; the best feasible point of another iterate is at most `feasible`.
    solution.conclude(Termination::ipopt(result.ipopt_status), tol, best_feasible);
    // The status stays the termination model's (an iteration cap is `not_converged`, only
    // Ipopt's local infeasibility is `infeasible`); the continuity remark only adds to why.
    if let Some(r) = &reason {
        solution.reason = Some(match solution.reason.take() {
            Some(why) => format!("{why}; {r}"),
            None => r.clone(),
        });
    }
    solution.seconds = started.elapsed().as_secs_f64();
    ContactOutcome {
        solution,
        violations: c.violations,
        parameterization,
        ipopt_status: result.ipopt_status,
        variables: sizes.0,
        constraints: sizes.1,
        jacobian_nonzeros: sizes.2,
        ipopt_seconds,
        callback_seconds,
        exact_hessian,
        rounds,
        pairs,
        dropped_continuity,
        reason,
        best_feasible,
    }
}
