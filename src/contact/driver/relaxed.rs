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
//! Obstacle rows are chosen by constraint generation as in the rounds of the main loop: the
//! pairs of [`crate::contact::pairs::select`] at the start, then the violated ones at each
//! solve's point, object snapshots left out.

use std::collections::HashSet;
use std::time::Instant;

use super::{candidate_at, finish, pairs_to_add, run_ipopt, sizes, Candidate, MAX_ROUNDS};
use crate::contact::budget::StopCause;
use crate::contact::kinematics::Kinematics;
use crate::contact::nlp::{ContactNlp, NlpSettings};
use crate::contact::pairs::{self, Pair};
use crate::contact::problem::{ContactProblem, CostKind};
use crate::contact::{ContactError, ContactOutcome, SolveOptions};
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
    /// would have started from, kept for the narrowed restart).
    pub start_poses: Vec<Pose>,
    /// Every point checked exactly (the start and each solve's final point).
    pub candidates: Vec<Candidate>,
    /// Ipopt iterations, wall seconds and callback seconds of all relaxed solves.
    pub iterations: usize,
    pub seconds: f64,
    pub callback_seconds: f64,
    /// The last Ipopt status (a stop ends the whole solve).
    pub status: Status,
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

/// Runs the relaxed solves (see the module docs) within `budget` iterations.
#[allow(clippy::too_many_arguments)]
pub(super) fn solve<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    settings: &NlpSettings,
    kin: &Kinematics,
    members: &[pairs::PairMember],
    margin: f64,
    budget: usize,
    started: Instant,
    mut observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<Relaxed, ContactError> {
    let tol = problem.solver.tolerance;
    // The start, with no pair rows: the projected guess.
    let none = NlpSettings {
        pairs: Some(Vec::new()),
        ..settings.clone()
    };
    let mut nlp = ContactNlp::new(problem, &none, Vec::new())?;
    let x0 = nlp.initial_x().to_vec();
    let start = candidate_at(&mut nlp, problem, kin, &x0)?;
    let start_poses = start.state.poses.clone();
    let mut out = Relaxed {
        start_poses,
        candidates: vec![start],
        iterations: 0,
        seconds: 0.0,
        callback_seconds: 0.0,
        status: Status::Failed,
        solved: None,
    };
    let mut cause = None;
    let mut poll = || {
        cause = options.stop.cause();
        cause.is_some()
    };
    let first = pairs::select(
        kin,
        members,
        &out.start_poses,
        margin,
        |_, _, _| 0.0,
        false,
        |p| members[p.m as usize].object,
        &mut poll,
    );
    let Ok((first, _)) = first else {
        return Err(ContactError::Stopped(
            cause.unwrap_or(StopCause::Interrupted),
        ));
    };
    let mut rows: HashSet<Pair> = first.into_iter().collect();
    let mut warm: Option<Vec<f64>> = None;
    for round in 1..=MAX_ROUNDS {
        let mut list: Vec<Pair> = rows.iter().copied().collect();
        list.sort_unstable();
        let with_rows = NlpSettings {
            pairs: Some(
                list.iter()
                    .map(|p| (p.k as usize, p.i as usize, p.m as usize))
                    .collect(),
            ),
            ..settings.clone()
        };
        let mut nlp = ContactNlp::new(problem, &with_rows, Vec::new())?;
        if let Some(x) = warm.take() {
            nlp.set_initial_x(x);
        }
        let result = run_ipopt(
            &mut nlp,
            problem,
            options,
            false,
            budget.saturating_sub(out.iterations),
            observer.as_deref_mut(),
        )?;
        out.iterations += result.iterations;
        out.seconds += result.seconds;
        out.callback_seconds += result.callback_seconds;
        out.status = result.status;
        let c = candidate_at(&mut nlp, problem, kin, &result.x)?;
        let converged = matches!(result.status, Status::Solved | Status::Feasible);
        if result.status == Status::Solved && c.max_violation <= tol {
            let m = Multipliers {
                lambda: &result.lambda,
                z_lower: &result.z_lower,
                z_upper: &result.z_upper,
            };
            let residuals = Residuals::kkt(&mut nlp, &result.x, m);
            let outcome = finish(
                problem,
                kin,
                c,
                residuals,
                &result,
                out.iterations,
                round,
                list.len(),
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
        let add = converged
            .then(|| {
                pairs_to_add(
                    kin,
                    members,
                    &c.state,
                    &rows,
                    None,
                    tol,
                    margin,
                    &options.stop,
                    true,
                )
            })
            .flatten();
        out.candidates.push(c);
        match add {
            Some(more) if out.iterations < budget => {
                rows.extend(more);
                warm = Some(result.x);
            }
            _ => break,
        }
    }
    Ok(out)
}
