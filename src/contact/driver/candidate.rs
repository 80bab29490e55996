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
use crate::nlp::problem::WithMultipliers;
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

/// The multipliers a round starts from (a warm start): `lambda` per row of the round's NLP,
/// `z_lower` / `z_upper` per variable, and the barrier parameter `mu` they belong to.
pub(super) struct StartDuals {
    pub lambda: Vec<f64>,
    pub z_lower: Vec<f64>,
    pub z_upper: Vec<f64>,
    pub mu: f64,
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
    run_ipopt_from(
        nlp,
        problem,
        options,
        feasibility_only,
        budget,
        observer,
        None,
    )
}

/// [`run_ipopt`], started from `duals` when given (Ipopt's warm start, see [`warm_options`]).
pub(super) fn run_ipopt_from<'o>(
    nlp: &mut ContactNlp<'_>,
    problem: &ContactProblem,
    options: &SolveOptions,
    feasibility_only: bool,
    budget: usize,
    observer: Option<&mut (dyn Observer + 'o)>,
    duals: Option<&StartDuals>,
) -> Result<SolveResult, ContactError> {
    let observer = observer.map(|o| o as &mut dyn Observer);
    let tol = problem.solver.tolerance;
    // The rounds' multipliers only when the caller asks for Ipopt's warm start (see
    // `warm_requested`).
    let push = interior_push(problem);
    let duals = duals.filter(|_| warm_requested(options));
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
    if let Some(push) = push {
        // The start's slacks and epigraph variables sit at their bounds (coinciding snapshots:
        // every pair row at phi = 0); see `interior_push`.
        for name in [
            "bound_push",
            "bound_frac",
            "slack_bound_push",
            "slack_bound_frac",
        ] {
            opts = opts.number(name, push);
        }
    }
    if let Some(d) = duals {
        opts = opts.number("mu_init", d.mu);
        if let Some(push) = push {
            for (name, value) in warm_pushes(push) {
                opts = opts.number(name, value);
            }
        }
    }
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
        // A warm start needs multipliers to start from: a solve without them (the first) is
        // Ipopt's cold start (from zero multipliers, the square slide at `N_t = 200` took 481
        // iterations instead of 188, 2026-12-17).
        if duals.is_none() && name == "warm_start_init_point" {
            continue;
        }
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
    let solver = crate::nlp::Solver::new(opts);
    let warm = duals.and_then(|d| WithMultipliers::new(nlp, &d.lambda, &d.z_lower, &d.z_upper));
    Ok(match warm {
        Some(mut warm) => solver.solve(&mut warm, observer)?,
        None => solver.solve(nlp, observer)?,
    })
}

/// Whether the caller asked for Ipopt's warm start (`warm_start_init_point = yes` among
/// [`SolveOptions::ipopt`]): then each round after the first starts from the multipliers of
/// the round before (the first, with none to start from, is Ipopt's cold start) for the rows that persist (the same pair, continuity or rate row; 0 for
/// a new row), with `mu_init` the barrier parameter that round ended at. Not the default: on
/// the square slide (2026-12-17, docs/benchmarks.md) it took the second solve at `N_t = 200`
/// from 61+24r iterations to 46+2r, but at 400 from 125+20r to more than 204+12r, and on the
/// examples and the generated family it took square-slide.toml from 50 to 55 iterations and
/// lost roll seed 1 of `bench_contact_family 5 5` (solved in 1 036, then feasible after 1 068).
pub(super) fn warm_requested(options: &SolveOptions) -> bool {
    options.ipopt.iter().any(|(name, value)| {
        name == "warm_start_init_point"
            && matches!(value, OptionValue::Str(s) if s.eq_ignore_ascii_case("yes"))
    })
}

/// A warm start's pushes of the point, the slacks and the bound multipliers off their bounds
/// where the rows are finer than Ipopt's pushes ([`interior_push`] gives `push`; elsewhere
/// Ipopt's own, 1e-3): the square slide at `N_t = 200`, 2026-12-17, second solve 46+2r
/// iterations with all five at `push`, 55+3r with the multipliers' at 1e-3, 219+21r with all
/// at 1e-6.
fn warm_pushes(push: f64) -> [(&'static str, f64); 5] {
    [
        ("warm_start_bound_push", push),
        ("warm_start_bound_frac", push),
        ("warm_start_slack_bound_push", push),
        ("warm_start_slack_bound_frac", push),
        ("warm_start_mult_bound_push", push),
    ]
}

/// Ipopt's default pushes (`bound_push`, `bound_frac` and their slack twins, 1e-2) and the
/// threshold below which the rows' own scale replaces them.
const IPOPT_PUSH: f64 = 1e-2;

/// The largest motion of a contact point between consecutive steps, in the object's frame or
/// in the world (`|p_i^O[k+1] - p_i^O[k]|`, `|O[k+1] p_i^O[k+1] - O[k] p_i^O[k]|`): the scale
/// of the pair rows between neighbouring snapshots, whose `phi` is at most about this much
/// at any motion that follows the contacts. 0 when nothing moves.
pub(in crate::contact) fn step_motion(problem: &ContactProblem) -> f64 {
    problem
        .steps
        .windows(2)
        .flat_map(|w| {
            w[0].contacts.iter().zip(&w[1].contacts).map(|(a, b)| {
                let local = (b.point_o - a.point_o).norm();
                let world = (w[1].pose.transform_point(&b.point_o)
                    - w[0].pose.transform_point(&a.point_o))
                .norm();
                local.max(world)
            })
        })
        .fold(0.0, f64::max)
}

/// Ipopt's pushes of the start off its bounds when the rows are finer than they: Ipopt moves
/// every slack and every variable at a bound (the epigraph `t_i[k] >= 0`) 1e-2 inside
/// (`bound_push`, `slack_bound_push`), a fixed amount; at a start where snapshots coincide
/// every pair row sits at `phi = 0` and its neighbours' `phi` cannot exceed about the step's
/// motion `delta` ([`step_motion`]), so when `delta < 1e-2` the pushed start asks the pair
/// rows for a clearance no nearby motion has, and Ipopt's first solve went to restoration and
/// local infeasibility (the square slide at `N_t` = 200, 400 and 1 000, docs/benchmarks.md).
/// Then the push is `1e-2 delta`: the same fraction of the rows' scale as Ipopt's default is
/// of an O(1) quantity. `None` (Ipopt's default) otherwise, and when nothing moves.
pub(in crate::contact) fn interior_push(problem: &ContactProblem) -> Option<f64> {
    let delta = step_motion(problem);
    (delta > 0.0 && delta < IPOPT_PUSH).then_some(IPOPT_PUSH * delta)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::samples;

    #[test]
    fn the_rounds_warm_start_only_when_the_caller_asks_for_it() {
        let mut options = SolveOptions::default();
        assert!(!warm_requested(&options));
        options.ipopt.push((
            "warm_start_init_point".into(),
            OptionValue::Str("no".into()),
        ));
        assert!(!warm_requested(&options));
        options.ipopt.push((
            "warm_start_init_point".into(),
            OptionValue::Str("yes".into()),
        ));
        assert!(warm_requested(&options));
        // Finer rows: all five pushes at the rows' scale.
        let push = interior_push(&samples::square_slide(400)).expect("finer rows");
        assert!(warm_pushes(push).iter().all(|&(_, v)| v == push));
    }

    #[test]
    fn step_motion_is_the_contacts_largest_step() {
        // The square slide's contacts move 1 / N_t along the edges of a static square.
        for n_t in [10, 200] {
            let delta = step_motion(&samples::square_slide(n_t));
            assert!((delta - 1.0 / n_t as f64).abs() < 1e-12, "{n_t}: {delta}");
        }
    }

    #[test]
    fn the_push_follows_the_rows_only_when_they_are_finer_than_ipopts() {
        assert_eq!(interior_push(&samples::square_slide(20)), None);
        assert_eq!(interior_push(&samples::square_slide(50)), None);
        let push = interior_push(&samples::square_slide(400)).expect("finer rows");
        assert!((push - 1e-2 / 400.0).abs() < 1e-15, "{push}");
        // Nothing moves: Ipopt's default.
        let mut still = samples::square_slide(400);
        let first = still.steps[0].contacts.clone();
        for step in &mut still.steps {
            step.contacts = first.clone();
        }
        assert_eq!(interior_push(&still), None);
    }

    #[test]
    fn every_contact_example_keeps_ipopts_pushes() {
        // The examples' steps move their contacts by more than 1e-2 of the object's radius
        // (in internal units, as the driver sees them): the rule changes nothing on them but
        // cam-80, whose constant cost ends its solve at the start that passes the exact check
        // (no Ipopt iteration).
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
        let mut seen = 0;
        for entry in std::fs::read_dir(dir).expect("problems/") {
            let path = entry.expect("entry").path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            if let Ok(crate::io::Problem::Contact(p)) = crate::io::load_problem(&path) {
                let internal = crate::contact::scale::ContactScale::of(&p)
                    .to_internal(&p)
                    .expect("internal");
                let cam_80 = path.file_name().is_some_and(|n| n == "cam-80.toml");
                assert_eq!(
                    interior_push(&internal).is_some(),
                    cam_80,
                    "{}",
                    path.display()
                );
                seen += 1;
            }
        }
        assert!(seen >= 10, "{seen} contact examples");
    }
}
