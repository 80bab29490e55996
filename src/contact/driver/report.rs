//! The outcome of a contact solve: the chosen point's solution, its status and figures.

use std::time::Instant;

use super::round::Context;
use super::{candidate_after_stop, Candidate};
use crate::contact::budget::{self, StopCause};
use crate::contact::costs::CostFunction;
use crate::contact::determined::VERDICT_MARGIN;
use crate::contact::exact::exact_check_stopping;
use crate::contact::kinematics::Kinematics;
use crate::contact::nlp::{ContactNlp, NlpSettings};
use crate::contact::problem::{ContactProblem, Parameterization};
use crate::contact::solution::{ContactSolution, UsedParameterization};
use crate::contact::{ContactError, ContactOutcome};
use crate::nlp::linear_solver::LinearSolver;
use crate::nlp::{IpoptStatus, NlpProblem, Residuals, SolveResult, StopRule, Termination};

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

/// What a solve's last Ipopt run was: its return status and linear solver, kept for the record
/// of a solve that a stop ends after it.
#[derive(Debug, Clone, Copy)]
pub(super) struct LastRun {
    pub ipopt_status: IpoptStatus,
    pub linear_solver: LinearSolver,
}

impl LastRun {
    pub(super) fn of(result: &SolveResult) -> Self {
        Self {
            ipopt_status: result.ipopt_status,
            linear_solver: result.linear_solver,
        }
    }
}

/// The outcome of a solve that a stop ended between Ipopt's runs or in one of the relaxed
/// solves ([`stopped_outcome`]): for `cause`, else `options.stop`'s, else an interruption,
/// after `iterations` Ipopt iterations (the last of them `last_run`, when Ipopt ran) and
/// `rounds` rounds.
pub(super) fn stopped_after(
    ctx: &Context<'_, '_>,
    best: Option<Candidate>,
    cause: Option<StopCause>,
    (iterations, last_run): (usize, Option<LastRun>),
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
        (stop, last_run),
        &ctx.options.stop,
        parameterization,
    )
}

/// The outcome of a solve stopped while an NLP was built or a point was checked (after
/// `last_run`, when Ipopt had run): the best feasible point seen, else the initial guess, with the exact check when it ends within its
/// grace after the stop (`check`), else unchecked (`max_violation` not known).
fn stopped_outcome(
    problem: &ContactProblem,
    kin: &Kinematics,
    extra: Vec<(f64, &dyn CostFunction)>,
    best: Option<Candidate>,
    (stop, last_run): (budget::Stopped, Option<LastRun>),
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
    if let Some(run) = last_run {
        // Ipopt ran: the record names its last run as for any other solve.
        solution.linear_solver = Some(run.linear_solver);
        solution.termination.ipopt = Some(run.ipopt_status.name().to_owned());
        solution.parameterization = Some(used_parameterization(parameterization));
    }
    stopped_by(&mut solution, stop.cause, tol, from_best);
    solution.seconds = stop.started.elapsed().as_secs_f64();
    let (variables, constraints, jacobian_nonzeros) = sizes(&nlp);
    Ok(ContactOutcome {
        solution,
        violations: c.violations,
        parameterization,
        // The last Ipopt run's status; none ran on the stopped round: the stop was requested.
        ipopt_status: last_run.map_or(crate::nlp::IpoptStatus::UserRequestedStop, |r| {
            r.ipopt_status
        }),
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

/// The parameterization an NLP built with `p` uses (`Auto` builds the full one).
fn used_parameterization(p: Parameterization) -> UsedParameterization {
    match p {
        Parameterization::Reduced => UsedParameterization::Reduced,
        Parameterization::Full | Parameterization::Auto => UsedParameterization::Full,
    }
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
    solution.parameterization = Some(used_parameterization(parameterization));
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

/// Before any solve: when continuity alone determines the motion
/// ([`crate::contact::determined`]), the outcome of its exact check (`solved` when it passes,
/// the only candidate; `infeasible` with the family, step and amount when it violates by more
/// than [`VERDICT_MARGIN`] tolerances), or `infeasible` when no motion meets continuity at
/// some step. Otherwise `None`, the determined motion (if any) written into `current`'s
/// initial guess. With the caller's Ipopt options the solve always runs (they ask for it);
/// without `project_initial_guess` a determined feasible motion is left to Ipopt.
/// Lengths in the reason are in object radii: `problem` is in internal units
/// (`crate::contact::scale`), whose object radius is 1.
pub(in crate::contact) fn by_continuity(
    problem: &ContactProblem,
    kin: &Kinematics,
    options: &crate::contact::SolveOptions,
    extra: &[(f64, &dyn CostFunction)],
    current: &mut ContactProblem,
    started: Instant,
) -> Result<Option<ContactOutcome>, ContactError> {
    use crate::contact::determined::{determine_until, Determination};
    let tol = problem.solver.tolerance;
    let verdicts = options.ipopt.is_empty() && options.ipopt_option_file.is_none();
    // A requested reduced parameterization is the caller's: its own checks (no free variable
    // when N_c >= N_d) come first.
    let requested = options
        .parameterization
        .unwrap_or(problem.solver.parameterization);
    if requested == Parameterization::Reduced {
        return Ok(None);
    }
    // A stop during the test or the check ends the solve here: the initial guess is written
    // (checked within the stop's grace, `stopped_outcome`), not checked a second time by a
    // round.
    let stopped = |extra: &[(f64, &dyn CostFunction)]| {
        let stop = budget::Stopped {
            cause: options.stop.cause().unwrap_or(StopCause::Interrupted),
            iterations: 0,
            rounds: 0,
            started,
        };
        stopped_outcome(
            problem,
            kin,
            extra.to_vec(),
            None,
            (stop, None),
            &options.stop,
            Parameterization::Full,
        )
        .map(Some)
    };
    let Some(found) = determine_until(problem, kin, &mut || options.stop.cause().is_some()) else {
        return stopped(extra);
    };
    let settings = NlpSettings {
        parameterization: Parameterization::Full,
        pairs: Some(Vec::new()),
        project_initial_guess: false,
        ..NlpSettings::default()
    };
    let (n_c, n_d) = (problem.num_contacts(), problem.effector.dofs.count());
    let (candidate, remark, nlp) = match found {
        Determination::Underdetermined(_) => return Ok(None),
        Determination::Inconsistent { .. } | Determination::NoMotion { .. } => {
            let remark = match found {
                Determination::Inconsistent { step, residual } => {
                    if residual <= VERDICT_MARGIN * tol {
                        return Ok(None);
                    }
                    format!(
                        "no motion meets continuity (Eq. 2.1) at step {step} from the fixed \
                         start (N_c = {n_c}, N_d = {n_d}, within the rate limits): every pose \
                         leaves a contact's residual of at least {residual:.3e} object radii; \
                         the initial guess is written"
                    )
                }
                Determination::NoMotion { step, chains, why } => format!(
                    "every motion that meets continuity (Eq. 2.1) from the fixed start \
                     (N_c = {n_c}, N_d = {n_d}; {chains} partial chains of its roots examined) \
                     violates Problem (2.3) by more than {VERDICT_MARGIN:.0e} tolerances; the \
                     deepest reaches step {step}, where {why} (lengths in object radii); the \
                     initial guess is written"
                ),
                _ => unreachable!("matched above"),
            };
            if !verdicts {
                return Ok(None);
            }
            let mut nlp = ContactNlp::new(problem, &settings, extra.to_vec())?;
            let x0 = nlp.initial_x().to_vec();
            let Some(c) = super::candidate_until(&mut nlp, problem, kin, &x0, &options.stop)?
            else {
                return stopped(extra);
            };
            (c, remark, nlp)
        }
        Determination::Determined(state) => {
            let mut nlp = ContactNlp::new(problem, &settings, extra.to_vec())?;
            let x = match nlp.layout() {
                crate::contact::layout::Layout::Full(l) => l.x_of(&state),
                crate::contact::layout::Layout::Reduced(_) => return Ok(None),
            };
            if nlp.evaluate(&x).is_err() {
                return Ok(None);
            }
            let Some(exact) = exact_check_stopping(problem, kin, nlp.state(), &options.stop) else {
                return stopped(extra);
            };
            let c = Candidate {
                state: nlp.state().clone(),
                objective: nlp.cost_at(Some(&exact.phi)),
                max_violation: exact.max_violation(),
                violations: exact.violations,
            };
            let v = &c.violations;
            let worst = v.non_penetration.max(v.obstacles).max(v.rates);
            let decided =
                c.max_violation <= tol || (v.continuity <= tol && worst > VERDICT_MARGIN * tol);
            // Without the projection of the initial guess the caller asks Ipopt to meet
            // continuity itself: only a violation's verdict ends the solve then.
            let passes = c.max_violation <= tol;
            if !verdicts || !decided || (passes && !options.project_initial_guess) {
                if options.project_initial_guess {
                    current.solver.initial_guess = Some(c.state.poses.clone());
                }
                return Ok(None);
            }
            let remark = if c.max_violation <= tol {
                format!(
                    "continuity (Eq. 2.1) determines the whole motion from the fixed start \
                     (N_c = {n_c}, N_d = {n_d}): its only motion passes the exact check, so it \
                     is the optimum of any cost"
                )
            } else {
                format!(
                    "continuity (Eq. 2.1) determines the whole motion from the fixed start \
                     (N_c = {n_c}, N_d = {n_d}), and that motion {}",
                    worst_violation(problem, &c, &exact.phi)
                )
            };
            (c, remark, nlp)
        }
    };
    let mut solution = ContactSolution::from_state(kin, &candidate.state);
    solution.objective = candidate.objective;
    solution.max_violation = candidate.max_violation;
    solution.parameterization = Some(UsedParameterization::Full);
    solution.residuals = Residuals::unknown(
        "no solve ran: continuity determines the motion (or shows that none exists)",
    );
    solution.conclude(
        Termination {
            ipopt: None,
            rule: StopRule::Determined,
        },
        tol,
        false,
    );
    // A usable point has no reason in its file (the rule says `determined`); the remark stays
    // in the outcome.
    if let Some(why) = solution.reason.take() {
        solution.reason = Some(format!("{why}; {remark}"));
    }
    solution.seconds = started.elapsed().as_secs_f64();
    let (variables, constraints, jacobian_nonzeros) = sizes(&nlp);
    Ok(Some(ContactOutcome {
        solution,
        violations: candidate.violations,
        parameterization: Parameterization::Full,
        // Ipopt did not run: continuity leaves the motion no degree of freedom (the code
        // Ipopt itself gives a problem without one).
        ipopt_status: crate::nlp::IpoptStatus::NotEnoughDegreesOfFreedom,
        variables,
        constraints,
        jacobian_nonzeros,
        ipopt_seconds: 0.0,
        callback_seconds: 0.0,
        exact_hessian: false,
        rounds: 0,
        pairs: 0,
        dropped_continuity: nlp.dropped_continuity_rows(),
        reason: Some(remark),
        best_feasible: false,
    }))
}

/// The family, step and amount of a determined motion's worst violation, in words (lengths in
/// object radii, turns in radians).
fn worst_violation(problem: &ContactProblem, c: &Candidate, phi: &[f64]) -> String {
    let v = &c.violations;
    let tol = problem.solver.tolerance;
    if v.non_penetration >= v.obstacles.max(v.rates) {
        let n_c = problem.num_contacts();
        // The deepest contact point inside another snapshot, Eq. (2.2).
        let (at, depth) =
            phi.iter().enumerate().fold(
                (0, 0.0f64),
                |(a, d), (j, &phi)| {
                    if -phi > d {
                        (j, -phi)
                    } else {
                        (a, d)
                    }
                },
            );
        return format!(
            "violates non-penetration (Eq. 2.2) by {depth:.3e} object radii: contact {} at \
             step {} lies inside another step's object",
            at % n_c,
            at / n_c
        );
    }
    if v.obstacles >= v.rates {
        return format!(
            "violates an obstacle (Eq. 2.3d) by {:.3e} object radii",
            v.obstacles
        );
    }
    let e = &problem.effector;
    let poses = &c.state.poses;
    for k in 1..poses.len() {
        let (a, b) = (&poses[k - 1], &poses[k]);
        let h = problem.steps[k].h;
        if let Some(w) = e.max_turn_rate.filter(|_| e.dofs.theta) {
            let excess = (b.theta - a.theta).abs() - h * w;
            if excess > tol && excess >= v.rates * (1.0 - 1e-12) {
                return format!(
                    "exceeds the turn-rate limit (Eq. 2.3f) by {excess:.3e} rad at step {k}"
                );
            }
        }
        if let Some(s) = e.max_speed.filter(|_| e.dofs.x || e.dofs.y) {
            let excess = (b.x - a.x).hypot(b.y - a.y) - h * s;
            if excess > tol && excess >= v.rates * (1.0 - 1e-12) {
                return format!(
                    "exceeds the speed limit (Eq. 2.3e) by {excess:.3e} object radii at step {k}"
                );
            }
        }
    }
    format!("violates a rate limit by {:.3e}", v.rates)
}
