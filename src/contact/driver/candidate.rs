//! The points the solve loop evaluates: one Ipopt run of a round's NLP ([`run_ipopt`]) and
//! the exact check of a point ([`candidate_until`], and on the stop path
//! [`candidate_after_stop`], which may leave it unchecked) that makes it a [`Candidate`] to
//! report. Every check polls the solve's stop.

use crate::contact::budget;
use crate::contact::exact::{self, exact_check_stopping, ExactCheck};
use crate::contact::kinematics::Kinematics;
use crate::contact::layout::State;
use crate::contact::nlp::ContactNlp;
use crate::contact::problem::ContactProblem;
use crate::contact::{ContactError, SolveOptions};
use crate::nlp::{Observer, OptionValue, SolveResult, SolverOptions};

/// A candidate point to report.
#[derive(Clone)]
pub(in crate::contact) struct Candidate {
    pub(in crate::contact) state: State,
    /// NaN (not known) for an unchecked point whose cost reads `phi` ([`Candidate::unchecked`]).
    pub(in crate::contact) objective: f64,
    /// NaN (not known) for an unchecked point: every comparison with a tolerance is false.
    pub(in crate::contact) max_violation: f64,
    pub(in crate::contact) violations: crate::contact::constraints::Violations,
}

impl Candidate {
    /// `nlp`'s current state with its exact check.
    fn checked(nlp: &ContactNlp<'_>, exact: ExactCheck) -> Self {
        Self {
            state: nlp.state().clone(),
            objective: nlp.cost_at(Some(&exact.phi)),
            max_violation: exact.max_violation(),
            violations: exact.violations,
        }
    }

    /// `nlp`'s current state when a stop cut its exact check short
    /// ([`crate::contact::exact::unchecked`]): `max_violation` is NaN, and so is the objective
    /// when a cost term reads `phi`.
    pub(in crate::contact) fn unchecked(
        nlp: &ContactNlp<'_>,
        problem: &ContactProblem,
        kin: &Kinematics,
    ) -> Self {
        Self::checked(nlp, exact::unchecked(problem, kin, nlp.state()))
    }
}

/// One Ipopt solve of `nlp` with the problem's tolerance and the remaining iteration budget.
pub(in crate::contact) fn run_ipopt<'o>(
    nlp: &mut ContactNlp<'_>,
    problem: &ContactProblem,
    options: &SolveOptions,
    feasibility_only: bool,
    budget: usize,
    observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<SolveResult, ContactError> {
    let observer = observer.map(|o| o as &mut dyn Observer);
    let tol = problem.solver.tolerance;
    // Ipopt's `tol` bounds the scaled optimality error; the contract's max_violation is
    // unscaled, so the constraint tolerance is set to the same value, and inequality bounds
    // are not relaxed (a relaxed bound would let phi end slightly negative).
    let mut opts = SolverOptions::default()
        .max_iterations(budget)
        .tolerance(tol)
        .number("constr_viol_tol", tol)
        .number("bound_relax_factor", 0.0)
        .string("mu_strategy", "adaptive")
        .verbose(options.verbose);
    if let Some(a) = options.acceptance {
        // With a constant cost every feasible point is optimal: complementarity is
        // irrelevant and the solve may stop at the first feasible iterate.
        let compl = if feasibility_only {
            1e20
        } else {
            a.complementarity
        };
        opts = opts
            .number("acceptable_tol", 1e20)
            .number("acceptable_dual_inf_tol", 1e20)
            .number("acceptable_constr_viol_tol", tol)
            .number("acceptable_compl_inf_tol", compl)
            .number("acceptable_obj_change_tol", a.objective_change)
            .integer(
                "acceptable_iter",
                i32::try_from(a.iterations).unwrap_or(i32::MAX),
            );
    }
    for (name, value) in &options.ipopt {
        opts = match value {
            OptionValue::Str(s) => opts.string(name, s),
            OptionValue::Num(v) => opts.number(name, *v),
            OptionValue::Int(v) => opts.integer(name, *v),
        };
    }
    if let Some(path) = &options.ipopt_option_file {
        opts = opts.option_file(path);
    }
    // The stop flag and deadline also act before the first iteration and inside a line search.
    let stop = options.stop.clone();
    opts = opts.stop_when(move || stop.cause().is_some());
    Ok(crate::nlp::Solver::new(opts).solve(nlp, observer)?)
}

/// Evaluates `nlp` at its own initial point (the projected guess), whose state is then
/// `nlp.state()`; a guess the layout cannot propagate is the error.
pub(in crate::contact) fn evaluate_start(nlp: &mut ContactNlp<'_>) -> Result<(), ContactError> {
    let x0 = nlp.initial_x().to_vec();
    nlp.evaluate(&x0).map_err(|e| {
        ContactError::Layout(crate::contact::layout::LayoutError::Propagation {
            step: 0,
            reason: e.reason,
        })
    })
}

/// The candidate at `x` (or, if `nlp` cannot be evaluated there, its start), with the exact
/// check polling `stop`
/// ([`crate::contact::exact::exact_check_stopping`]): `None` when a stop cut it short.
pub(super) fn candidate_until(
    nlp: &mut ContactNlp<'_>,
    problem: &ContactProblem,
    kin: &Kinematics,
    x: &[f64],
    stop: &budget::StopCheck,
) -> Result<Option<Candidate>, ContactError> {
    if nlp.evaluate(x).is_err() {
        evaluate_start(nlp)?;
    }
    Ok(exact_check_stopping(problem, kin, nlp.state(), stop).map(|e| Candidate::checked(nlp, e)))
}

/// The candidate at `x` (or, if `nlp` cannot be evaluated there, its start) on the stop path:
/// checked when the exact check ends within its grace after the stop
/// ([`crate::contact::exact::exact_check_stopping`]), else [`Candidate::unchecked`].
pub(super) fn candidate_after_stop(
    nlp: &mut ContactNlp<'_>,
    problem: &ContactProblem,
    kin: &Kinematics,
    x: &[f64],
    stop: &budget::StopCheck,
) -> Result<Candidate, ContactError> {
    Ok(match candidate_until(nlp, problem, kin, x, stop)? {
        Some(c) => c,
        None => Candidate::unchecked(nlp, problem, kin),
    })
}
