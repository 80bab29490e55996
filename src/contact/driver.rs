//! The solve loop of [`crate::contact::solve_with_costs`]: an optional smoothed first solve,
//! then constraint generation over (point, member) pairs, and the choice of the point to
//! report.
//!
//! 1. With `smoothing` (the file's `[solver] smoothing` or [`SolveOptions::smoothed_first`]),
//!    a first solve in the union form with the soft-min SDF; its motion warm-starts the rest.
//!    Otherwise, when the cost is of the motion alone, the relaxed solve ([`relaxed`]: no
//!    object non-penetration rows); its optimum ends the solve when it passes the exact
//!    check, else the rounds start from the initial guess.
//! 2. Rounds: solve with the current pairs (first those within [`pair_margin`] of the initial
//!    guess); at the round's final point check every pair exactly (bounding circles first);
//!    when a pair not among the rows is violated (or, for `J_d`, lower than its point's
//!    epigraph variable), add every pair within the margin there and solve again from that
//!    point. `max_iterations` caps the iterations of all solves together. One round is
//!    [`round::run`], which also serves the relaxed solve (obstacle members only).
//!    With `J_d` and coinciding snapshots at the initial guess, the rounds first use the
//!    edge-lines rows of convex members, then the exact rows from that phase's point.
//! 3. The reported point: Ipopt's last iterate when it converged and passes the exact check
//!    (the exact union SDF of Eq. (2.2), `crate::contact::exact`); otherwise the feasible
//!    point of lowest cost among every point evaluated, when there is one (never an
//!    infeasible last iterate after a feasible point was seen).
//! 4. Without a given `initial_guess`, the default start candidates are ranked once; a solve
//!    from one that ends with no feasible point, or makes no progress to feasibility, is run
//!    again from the next ([`starts`], [`solve_problem`]).

use std::time::Instant;

use crate::contact::budget;
use crate::contact::costs::CostFunction;
use crate::contact::kinematics::Kinematics;
use crate::contact::nlp::{pair_margin, select_pairs, ContactNlp, NlpSettings};
use crate::contact::pairs::{self, Pair};
use crate::contact::problem::{ContactProblem, CostKind, Parameterization};
use crate::contact::{ContactError, ContactOutcome, SolveOptions};
use crate::geometry::composite::{SdfSettings, Smoothing};
use crate::nlp::residuals::Multipliers;
use crate::nlp::{Observer, Residuals, Status, StopRule, Termination};

mod candidate;
mod relaxed;
mod report;
mod round;
mod starts;

use candidate::{candidate_after_stop, candidate_until};
pub(super) use candidate::{run_ipopt, Candidate};

use report::{finish, sizes, stopped_after, stopped_by};
use round::{Context, Request, Round};

/// The most constraint-generation rounds.
pub(super) const MAX_ROUNDS: usize = 12;

/// See the module docs. Without a given `initial_guess`, the default start candidates are
/// ranked once (`crate::contact::guess::ranked_starts`) and solved in turn, up to
/// [`starts::MAX_STARTS`], until one finds a feasible point; `max_iterations` caps them
/// together, and a start that makes no progress to feasibility is abandoned for the next
/// ([`starts`]). The outcome reported is the first that found a feasible point, else the one
/// of least violation, and a stop (Ctrl-C, a time limit) during a later start gives the status
/// and rule of the whole solve.
pub(crate) fn solve_problem<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    extra: Vec<(f64, &dyn CostFunction)>,
    observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<ContactOutcome, ContactError> {
    starts::solve_problem(problem, options, extra, observer)
}

/// One solve from the problem's start (see the module docs).
fn solve_from<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    extra: Vec<(f64, &dyn CostFunction)>,
    mut observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<ContactOutcome, ContactError> {
    let started = Instant::now();
    // Refused before anything that grows with the problem is allocated.
    budget::check(problem, &options.limits)?;
    let tol = problem.solver.tolerance;
    let budget = problem.solver.max_iterations;
    let kin = Kinematics::new(problem);
    let feasibility_only = extra.is_empty()
        && problem
            .cost
            .iter()
            .all(|t| t.weight == 0.0 || matches!(t.kind, CostKind::Constant));
    let requested = options
        .parameterization
        .unwrap_or(problem.solver.parameterization);
    let parameterization = crate::contact::nlp::resolve_parameterization(problem, requested);
    let mut current = problem.clone();
    // Continuity may determine the whole motion (`crate::contact::determined`): its exact
    // check then decides, or the motion becomes the start.
    if let Some(outcome) =
        report::by_continuity(problem, &kin, options, &extra, &mut current, started)?
    {
        return Ok(outcome);
    }
    let mut used = 0usize;
    // The last Ipopt run of this solve, for the record of a stop between runs.
    let mut last_run = None;
    let mut ipopt_seconds = 0.0;
    let mut callback_seconds = 0.0;
    let mut best: Option<Candidate> = None;
    let consider = |best: &mut Option<Candidate>, c: Candidate| {
        if c.max_violation <= tol && best.as_ref().is_none_or(|b| c.objective < b.objective) {
            *best = Some(c);
        }
    };
    // 1. The smoothed first solve.
    let smoothing = options.smoothed_first.or(problem
        .solver
        .smoothing
        .map(|radius| Smoothing::SoftMin { radius }));
    if let Some(smoothing) = smoothing {
        budget::check_union(problem, &options.limits)?;
        let settings = NlpSettings {
            parameterization,
            reduced: options.reduced.clone(),
            project_initial_guess: options.project_initial_guess,
            sdf: SdfSettings { smoothing },
            pairs: None,
            exact_hessian: false,
            union_form: true,
            edge_lines: false,
            stop: options.stop.clone(),
        };
        let mut nlp = ContactNlp::new(problem, &settings, extra.clone())?;
        let result = run_ipopt(
            &mut nlp,
            problem,
            options,
            feasibility_only,
            budget,
            observer.as_deref_mut(),
        )?;
        used += result.iterations;
        ipopt_seconds += result.seconds;
        callback_seconds += result.callback_seconds;
        let c = candidate_after_stop(&mut nlp, problem, &kin, &result.x, &options.stop)?;
        current.solver.initial_guess = Some(c.state.poses.clone());
        consider(&mut best, c);
        if result.status.is_stop() {
            let c = best.take().map_or_else(
                || candidate_after_stop(&mut nlp, problem, &kin, &result.x, &options.stop),
                Ok,
            )?;
            let mut outcome = finish(
                problem,
                &kin,
                c,
                Residuals::unknown("the solve was stopped: the written point is the best one seen"),
                &result,
                used,
                0,
                0,
                0,
                false,
                parameterization,
                ipopt_seconds,
                callback_seconds,
                started,
                None,
                true,
                sizes(&nlp),
            );
            // Ipopt's stop can be `options.stop`'s (polled before every evaluation): its cause.
            if let Some(cause) = options.stop.cause() {
                stopped_by(&mut outcome.solution, cause, tol, true);
            }
            return Ok(outcome);
        }
    }
    // 2. Constraint generation over pairs.
    let members = pairs::members(problem);
    let ctx = Context {
        problem,
        options,
        kin: &kin,
        members: &members,
        extra,
        feasibility_only,
    };
    let mut margin = pair_margin(problem);
    let mut narrowed = false;
    let mut union_form = false;
    let mut pair_rows: Option<Vec<(usize, usize, usize)>> = None;
    let mut start_poses: Vec<crate::geometry::Pose> = Vec::new();
    let mut warm_x: Option<round::Warm> = None;
    let mut rounds = 0;
    // From a start with coinciding snapshots, a problem with J_d is solved first with the
    // edge-lines rows (`crate::contact::pairs::PairMember::edge_lines`), then with the exact
    // rows from that phase's point: the edge-lines rows have the exact rows' zero set and sign,
    // so that point is a feasible start away from the degenerate one (docs/contact-solver.md).
    let mut edge_phase = crate::contact::guess::initial_poses(&current)
        .is_some_and(|poses| pairs::coinciding_snapshots(&members, &poses))
        && problem
            .cost
            .iter()
            .any(|t| t.weight > 0.0 && matches!(t.kind, CostKind::Proximity));
    // 2. The relaxed first solve (`relaxed`): its optimum ends the solve when it is feasible.
    let relax = options.relaxed_first
        && smoothing.is_none()
        && !feasibility_only
        && parameterization == Parameterization::Full
        && relaxed::applies(problem, !ctx.extra.is_empty());
    if relax {
        let settings = NlpSettings {
            parameterization,
            reduced: options.reduced.clone(),
            project_initial_guess: options.project_initial_guess,
            sdf: SdfSettings::default(),
            pairs: Some(Vec::new()),
            exact_hessian: options.exact_hessian,
            union_form: false,
            edge_lines: false,
            stop: options.stop.clone(),
        };
        let r = relaxed::solve(
            &ctx,
            &settings,
            margin,
            budget.min(relaxed::MAX_ITERATIONS),
            started,
            observer.as_deref_mut(),
        )?;
        used += r.iterations;
        ipopt_seconds += r.seconds;
        callback_seconds += r.callback_seconds;
        // The relaxed start is the first round's: checked once, there.
        start_poses = r.start_poses;
        last_run = r.last_run;
        for c in r.candidates {
            consider(&mut best, c);
        }
        if let Some(cause) = r.stopped {
            return stopped_after(
                &ctx,
                best,
                Some(cause),
                (used, last_run),
                0,
                started,
                parameterization,
            );
        }
        if let Some(outcome) = r.solved {
            return Ok(outcome);
        }
        // A relaxed optimum that fails the exact check does not start the rounds: on the
        // generated family (2026-12-17) the rounds from it took more iterations than from the
        // initial guess (slide seed 6: 2203, interrupted, against 86), see
        // docs/contact-solver.md. The rounds start from the guess as before.
    }
    loop {
        rounds += 1;
        let settings = NlpSettings {
            parameterization,
            reduced: options.reduced.clone(),
            project_initial_guess: options.project_initial_guess,
            sdf: SdfSettings::default(),
            pairs: pair_rows.clone(),
            exact_hessian: options.exact_hessian,
            union_form,
            edge_lines: edge_phase,
            stop: options.stop.clone(),
        };
        // With a constant cost (Eq. 2.3a) a start that passes the exact check is optimal:
        // Ipopt is asked for no iteration (its barrier centering would only move the point).
        // Not when the caller set Ipopt options: those ask for Ipopt's run and its checks
        // of them (an unknown linear solver must still fail).
        let req = Request {
            from: &current,
            settings,
            warm_x: warm_x.take(),
            // Every later round starts at a point checked already; so does the first after
            // the relaxed solve (its start).
            check_start: rounds == 1 && !relax,
            feasible_start_ends: feasibility_only
                && rounds == 1
                && options.ipopt.is_empty()
                && options.ipopt_option_file.is_none(),
            budget: budget.saturating_sub(used),
            generate: !union_form && rounds < MAX_ROUNDS,
            obstacles_only: false,
            margin,
        };
        let done = match round::run(&ctx, req, best.is_some(), observer.as_deref_mut())? {
            Round::Cut(cut) => {
                used += cut.iterations;
                for c in cut.checked {
                    consider(&mut best, c);
                }
                return stopped_after(
                    &ctx,
                    best,
                    cut.cause,
                    (used, last_run),
                    rounds - 1,
                    started,
                    parameterization,
                );
            }
            Round::Done(done) => *done,
        };
        let round::Done {
            mut nlp,
            result,
            start,
            start_met,
            seen,
            last,
            rows,
            add,
            stopped,
            warm,
        } = done;
        if let Some(start) = start {
            if start_poses.is_empty() {
                start_poses = start.state.poses.clone();
            }
            consider(&mut best, start);
        }
        if let Some(c) = seen {
            consider(&mut best, c);
        }
        used += result.iterations;
        last_run = Some(report::LastRun::of(&result));
        ipopt_seconds += result.seconds;
        callback_seconds += result.callback_seconds;
        // With a constant cost (Eq. 2.3a) every feasible point is optimal, so Ipopt's
        // acceptable stop at a point that passes the exact check is a converged solve.
        let feasibility_met = feasibility_only
            && (start_met
                || result.ipopt_status == crate::nlp::IpoptStatus::SolvedToAcceptableLevel)
            && last.max_violation <= tol;
        let converged_here = !edge_phase
            && (result.status == Status::Solved || feasibility_met)
            && last.max_violation <= tol;
        let n_pairs = rows.len();
        let cause = options.stop.cause();
        let stopped = stopped || used >= budget || rounds >= MAX_ROUNDS;
        if edge_phase && !stopped && add.is_none() {
            // The edge-lines phase is over: the exact rows from its point when that passes the
            // exact check, else from the best feasible point seen.
            edge_phase = false;
            pair_rows = None;
            let from = if last.max_violation <= tol {
                Some(last.state.poses.clone())
            } else {
                best.as_ref().map(|b| b.state.poses.clone())
            };
            current = problem.clone();
            current.solver.initial_guess = from.or(current.solver.initial_guess.take());
            // The exact rows start from the phase's multipliers (the same pairs' rows).
            if last.max_violation <= tol {
                warm_x = Some(warm.duals_only());
            }
            consider(&mut best, last);
            continue;
        }
        let failed = !stopped && add.is_none() && !converged_here;
        if failed
            && narrowed
            && !union_form
            && budget::check_union(problem, &options.limits).is_ok()
        {
            // Last: the union form (one exact-SDF row per point, limited-memory), from the
            // initial guess.
            union_form = true;
            current = problem.clone();
            consider(&mut best, last);
            continue;
        }
        if failed && !narrowed {
            // Many nearly active pairs at a degenerate start (coinciding snapshots) can leave
            // Ipopt's linearizations inconsistent: once, start again from the initial guess with
            // a tenth of the margin (fewer rows; constraint generation adds what is needed).
            narrowed = true;
            margin *= 0.1;
            pair_rows = Some(
                select_pairs(
                    &kin,
                    &members,
                    &start_poses,
                    margin,
                    crate::contact::nlp::continuity_determined(problem),
                    &options.stop,
                )?
                .iter()
                .map(|p| (p.k as usize, p.i as usize, p.m as usize))
                .collect(),
            );
            current = problem.clone();
            consider(&mut best, last);
            continue;
        }
        match add {
            Some(near) => {
                let mut all: Vec<Pair> = rows.into_iter().chain(near).collect();
                all.sort_unstable();
                all.dedup();
                pair_rows = Some(
                    all.iter()
                        .map(|p| (p.k as usize, p.i as usize, p.m as usize))
                        .collect(),
                );
                // The next round starts from this round's point when it passes the exact
                // check; otherwise from the best feasible point seen, which meets every pair
                // row (the union's SDF is the minimum over its members): from an infeasible
                // point, the added rows can leave Ipopt at a local infeasibility.
                let restart = (last.max_violation > tol)
                    .then(|| best.as_ref().map(|b| b.state.poses.clone()))
                    .flatten();
                match restart {
                    Some(poses) => current.solver.initial_guess = Some(poses),
                    None => {
                        current.solver.initial_guess = Some(last.state.poses.clone());
                        if parameterization == Parameterization::Full {
                            warm_x = Some(warm);
                        }
                    }
                }
                consider(&mut best, last);
            }
            None => {
                let converged = converged_here;
                let dropped = nlp.dropped_continuity_rows();
                let hessian = nlp.has_exact_hessian();
                let (chosen, from_best) = if converged {
                    (last, false)
                } else {
                    match best.take() {
                        Some(b) if b.max_violation <= tol => (b, true),
                        _ => (last, false),
                    }
                };
                let reason = (!converged
                    && chosen.max_violation > tol
                    && dropped > 0
                    && chosen.violations.continuity > tol)
                    .then(|| {
                        format!(
                            "the continuity rows are over-determined (N_c = {} > N_d = {}) and \
                             no point meeting them was found from this start; that does not show \
                             that none exists: the default start or another initial_guess may \
                             find one",
                            problem.num_contacts(),
                            problem.effector.dofs.count(),
                        )
                    });
                // KKT residuals at Ipopt's own last iterate; the best feasible point of an
                // earlier iterate or round has no multipliers of its own.
                let residuals = if from_best {
                    Residuals::unknown(
                        "the written point is the best feasible point evaluated, not Ipopt's \
                         last iterate: no multipliers belong to it",
                    )
                } else {
                    let m = Multipliers {
                        lambda: &result.lambda,
                        z_lower: &result.z_lower,
                        z_upper: &result.z_upper,
                    };
                    Residuals::kkt(&mut nlp, &result.x, m)
                };
                let mut outcome = finish(
                    problem,
                    &kin,
                    chosen,
                    residuals,
                    &result,
                    used,
                    rounds,
                    n_pairs,
                    dropped,
                    hessian,
                    parameterization,
                    ipopt_seconds,
                    callback_seconds,
                    started,
                    reason,
                    from_best,
                    sizes(&nlp),
                );
                if feasibility_met && !from_best {
                    let rule = Termination::by(StopRule::FeasiblePoint, result.ipopt_status);
                    outcome.solution.conclude(rule, tol, false);
                }
                if let Some(cause) = cause.or_else(|| options.stop.cause()) {
                    stopped_by(&mut outcome.solution, cause, tol, from_best);
                }
                return Ok(outcome);
            }
        }
    }
}
