//! The relaxed first solve: the problem without the object's non-penetration rows
//! (continuity, rates, obstacles and the cost), whose motion starts the pair form.
//!
//! Why: the default initial guess has the effector follow the object, so every snapshot
//! coincides with its neighbours in the effector frame and every pair row between them is
//! exactly zero with a zero gradient along the step's own motion (Eq. (2.2) holds to second
//! order either way). Ipopt's interior point needs those rows strictly positive, so each step
//! leaves the coinciding start on one side and cannot cross back: on the pickups the steps
//! that left backwards (rising slightly faster than the disk) stay at the following motion,
//! the staircase of local optima whose `J_y` is a whole number of `0.03^2`. The relaxed
//! optimum moves every step the way the cost wants before any such row is written. Where it
//! also passes the exact check of Eq. (2.2) (pickups 1-3, jars 1-2) the solve ends there;
//! otherwise the pair form starts from the initial guess as before (docs/contact-solver.md, "The pickup staircase and
//! the relaxed first solve").
//!
//! Obstacle rows are chosen by constraint generation with the rounds of the main loop
//! ([`super::round`], obstacles only): at the start the pairs of
//! [`crate::contact::pairs::select`] for each obstacle in turn (its cap of pairs per point is
//! per obstacle here, so that two obstacles do not share it: on pickup 2 the symmetry plane's
//! far steps were left out, a second round took 11 more iterations), then the violated ones at
//! each solve's point, object snapshots left out.

use std::collections::HashSet;
use std::time::Instant;

use super::round::{self, Context, Request, Round};
use super::{finish, sizes, Candidate, MAX_ROUNDS};
use crate::contact::budget::StopCause;
use crate::contact::nlp::{ContactNlp, NlpSettings};
use crate::contact::pairs::{self, Pair};
use crate::contact::problem::{ContactProblem, CostKind};
use crate::contact::{ContactError, ContactOutcome};
use crate::geometry::Pose;
use crate::nlp::residuals::Multipliers;
use crate::nlp::{Observer, Residuals, Status};

/// The most iterations of all relaxed solves together: a relaxed optimum that ends the solve
/// takes 5-19 on the examples, but on the generated family (2026-12-17) the relaxed solve of
/// slide seed 6 took about 1 900 before the pair form solved it from the guess in 86.
pub(super) const MAX_ITERATIONS: usize = 100;

/// What the relaxed solve leaves for the main loop.
pub(super) struct Relaxed {
    /// The start of the relaxed solve: the projected initial guess (what the first round
    /// starts from, kept for the narrowed restart).
    pub start_poses: Vec<Pose>,
    /// Every point checked exactly (the start and each solve's final point).
    pub candidates: Vec<Candidate>,
    /// Ipopt iterations, wall seconds and callback seconds of all relaxed solves.
    pub iterations: usize,
    pub seconds: f64,
    pub callback_seconds: f64,
    /// Set when a stop ended the relaxed solve (Ipopt's or `options.stop`'s): it ends the
    /// whole solve.
    pub stopped: Option<StopCause>,
    /// The last Ipopt run of the relaxed solves, when one ran (for the record of a stop).
    pub last_run: Option<super::report::LastRun>,
    /// The outcome when the relaxed optimum met Ipopt's tolerance and passes the exact check
    /// of every constraint: then it is a local optimum of the whole problem (its feasible set
    /// is a subset of the relaxed one), a KKT point with zero multipliers on the rows left
    /// out, and the solve ends there.
    pub solved: Option<ContactOutcome>,
}

/// Whether the relaxed solve is run: the cost has a term of the motion alone and no `J_d`
/// (whose epigraph needs the object rows to be bounded), built-in terms only (a user term
/// could be unbounded without the object rows).
pub(super) fn applies(problem: &ContactProblem, user_terms: bool) -> bool {
    let active = || problem.cost.iter().filter(|t| t.weight != 0.0);
    !user_terms
        && active().any(|t| !matches!(t.kind, CostKind::Constant))
        && active().all(|t| !matches!(t.kind, CostKind::Proximity))
}

/// The first obstacle rows at `poses`: per obstacle, the pairs [`pairs::select`] keeps among
/// that obstacle's members (`None` when a stop cut the scan short).
fn first_obstacle_pairs(
    ctx: &Context<'_, '_>,
    poses: &[Pose],
    margin: f64,
) -> Option<HashSet<Pair>> {
    let (kin, members) = (ctx.kin, ctx.members);
    let n_obstacles = ctx.problem.obstacles.len();
    // Obstacle member `N_t + 1 + j N_obs + o` is obstacle `o` seen at step `j`.
    let obstacle = |m: usize| (m - (kin.n_t + 1)) % n_obstacles;
    let mut rows = HashSet::new();
    for o in 0..n_obstacles {
        let (pairs, _) = pairs::select(
            kin,
            members,
            poses,
            margin,
            |_, _, _| 0.0,
            false,
            |p| members[p.m as usize].object || obstacle(p.m as usize) != o,
            &mut || ctx.options.stop.cause().is_some(),
        )
        .ok()?;
        rows.extend(pairs);
    }
    Some(rows)
}

/// Runs the relaxed solves (see the module docs) within `budget` iterations; `settings` are
/// those of the pair form (their pairs are replaced).
pub(super) fn solve<'o>(
    ctx: &Context<'_, '_>,
    settings: &NlpSettings,
    margin: f64,
    budget: usize,
    started: Instant,
    mut observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<Relaxed, ContactError> {
    let problem = ctx.problem;
    let tol = problem.solver.tolerance;
    let with_pairs = |pairs: &HashSet<Pair>| {
        let mut list: Vec<Pair> = pairs.iter().copied().collect();
        list.sort_unstable();
        NlpSettings {
            pairs: Some(
                list.iter()
                    .map(|p| (p.k as usize, p.i as usize, p.m as usize))
                    .collect(),
            ),
            ..settings.clone()
        }
    };
    // The start's poses (the projected guess) choose the first obstacle rows; its exact check
    // is the first round's.
    let mut nlp = ContactNlp::new(problem, &with_pairs(&HashSet::new()), Vec::new())?;
    super::candidate::evaluate_start(&mut nlp)?;
    let start_poses = nlp.state().poses.clone();
    drop(nlp);
    let mut out = Relaxed {
        start_poses,
        candidates: Vec::new(),
        iterations: 0,
        seconds: 0.0,
        callback_seconds: 0.0,
        stopped: None,
        last_run: None,
        solved: None,
    };
    let stop_cause =
        |ctx: &Context<'_, '_>| ctx.options.stop.cause().unwrap_or(StopCause::Interrupted);
    let Some(mut rows) = first_obstacle_pairs(ctx, &out.start_poses, margin) else {
        out.stopped = Some(stop_cause(ctx));
        return Ok(out);
    };
    let mut warm: Option<round::Warm> = None;
    for round in 1..=MAX_ROUNDS {
        let req = Request {
            from: problem,
            settings: with_pairs(&rows),
            warm_x: warm.take(),
            check_start: round == 1,
            feasible_start_ends: false,
            budget: budget.saturating_sub(out.iterations),
            generate: round < MAX_ROUNDS,
            obstacles_only: true,
            margin,
        };
        let has_best = out.candidates.iter().any(|c| c.max_violation <= tol);
        let done = match round::run(ctx, req, has_best, observer.as_deref_mut())? {
            Round::Cut(cut) => {
                out.iterations += cut.iterations;
                out.candidates.extend(cut.checked);
                out.stopped = Some(cut.cause.unwrap_or(StopCause::Interrupted));
                return Ok(out);
            }
            Round::Done(done) => *done,
        };
        let round::Done {
            mut nlp,
            result,
            start,
            seen,
            last,
            add,
            warm: next,
            ..
        } = done;
        out.iterations += result.iterations;
        out.last_run = Some(super::report::LastRun::of(&result));
        out.seconds += result.seconds;
        out.callback_seconds += result.callback_seconds;
        out.candidates.extend(start.into_iter().chain(seen));
        if result.status.is_stop() {
            // The deadline or flag that stopped Ipopt's observer, when it is ours too.
            out.stopped = Some(ctx.options.stop.cause().unwrap_or(
                if result.status == Status::TimeLimit {
                    StopCause::TimeLimit
                } else {
                    StopCause::Interrupted
                },
            ));
            out.candidates.push(last);
            return Ok(out);
        }
        if result.status == Status::Solved && last.max_violation <= tol {
            let m = Multipliers {
                lambda: &result.lambda,
                z_lower: &result.z_lower,
                z_upper: &result.z_upper,
            };
            let residuals = Residuals::kkt(&mut nlp, &result.x, m);
            let outcome = finish(
                problem,
                ctx.kin,
                last,
                residuals,
                &result,
                out.iterations,
                round,
                rows.len(),
                nlp.dropped_continuity_rows(),
                nlp.has_exact_hessian(),
                settings.parameterization,
                out.seconds,
                out.callback_seconds,
                started,
                None,
                false,
                sizes(&nlp),
            );
            out.solved = Some(outcome);
            return Ok(out);
        }
        out.candidates.push(last);
        match add {
            Some(more) if out.iterations < budget => {
                rows.extend(more);
                warm = Some(next);
            }
            _ => break,
        }
    }
    Ok(out)
}
