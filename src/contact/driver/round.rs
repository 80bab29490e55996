//! One constraint-generation round, shared by the main loop and the relaxed solve
//! ([`super::relaxed`]): the NLP of the given pair rows, its warm start, one Ipopt run, the
//! exact checks of the points it leaves (the start, the best feasible iterate, the last
//! iterate) and the pairs to add at the last one.

use std::collections::HashSet;

use super::{candidate_until, run_ipopt, Candidate};
use crate::contact::budget::{self, StopCause};
use crate::contact::constraints::Row;
use crate::contact::costs::CostFunction;
use crate::contact::kinematics::Kinematics;
use crate::contact::layout::State;
use crate::contact::nlp::{ContactNlp, NlpSettings};
use crate::contact::pairs::{self, Pair};
use crate::contact::problem::ContactProblem;
use crate::contact::{ContactError, SolveOptions};
use crate::nlp::{Observer, SolveResult, Status};

/// What every round of one solve shares.
pub(super) struct Context<'a, 'c> {
    /// The problem as given (the exact checks are of it).
    pub problem: &'a ContactProblem,
    pub options: &'a SolveOptions,
    pub kin: &'a Kinematics,
    pub members: &'a [pairs::PairMember],
    pub extra: Vec<(f64, &'c dyn CostFunction)>,
    /// The cost is constant (Eq. 2.3a): every feasible point is optimal.
    pub feasibility_only: bool,
}

/// One round's request.
pub(super) struct Request<'s> {
    /// The problem whose initial guess starts the round.
    pub from: &'s ContactProblem,
    pub settings: NlpSettings,
    /// Ipopt's start instead of the NLP's own initial point.
    pub warm_x: Option<Vec<f64>>,
    /// Check the start exactly (the first round of a solve; a later round starts at a point
    /// checked already).
    pub check_start: bool,
    /// Ask Ipopt for no iteration when the checked start passes the exact check (a constant
    /// cost with no caller's Ipopt options).
    pub feasible_start_ends: bool,
    /// The iterations left.
    pub budget: usize,
    /// Choose the pairs to add at the last iterate (not in the last round or the union form).
    pub generate: bool,
    /// Only obstacle members are added (the relaxed solve), and only after Ipopt converged.
    pub obstacles_only: bool,
    /// The pair margin of [`pairs::select`].
    pub margin: f64,
}

/// A round that ran Ipopt to its end.
pub(super) struct Done<'p> {
    pub nlp: ContactNlp<'p>,
    pub result: SolveResult,
    /// The start's candidate, when it was checked.
    pub start: Option<Candidate>,
    /// Ipopt was asked for no iteration (see [`Request::feasible_start_ends`]).
    pub start_met: bool,
    /// The best feasible iterate Ipopt evaluated (tested against the NLP's rows), checked.
    pub seen: Option<Candidate>,
    /// Ipopt's last iterate, checked.
    pub last: Candidate,
    /// The pair rows of this round.
    pub rows: HashSet<Pair>,
    /// The pairs to add, `None` when no pair outside the rows is violated at `last` (or
    /// nothing was to be generated).
    pub add: Option<Vec<Pair>>,
    /// Ipopt or `options.stop` stopped the round, or it used the iterations left.
    pub stopped: bool,
}

/// A round that a stop cut short: the candidates it checked before, and its iterations.
pub(super) struct Cut {
    pub cause: Option<StopCause>,
    pub iterations: usize,
    pub checked: Vec<Candidate>,
}

/// The end of one round.
pub(super) enum Round<'p> {
    Done(Box<Done<'p>>),
    Cut(Cut),
}

/// Runs one round (see the module docs). `has_best`: a feasible point was seen before, so a
/// stop during the last iterate's check ends the solve there (otherwise the last iterate is
/// written unchecked, [`Candidate::unchecked`]: its `max_violation` not known).
pub(super) fn run<'p, 'c: 'p, 'o>(
    ctx: &Context<'_, 'c>,
    req: Request<'p>,
    has_best: bool,
    observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<Round<'p>, ContactError> {
    let (problem, kin, stop) = (ctx.problem, ctx.kin, &ctx.options.stop);
    let tol = problem.solver.tolerance;
    let cut = |iterations, checked| {
        Ok(Round::Cut(Cut {
            cause: stop.cause(),
            iterations,
            checked,
        }))
    };
    let mut nlp = match ContactNlp::new(req.from, &req.settings, ctx.extra.clone()) {
        Err(ContactError::Stopped(cause)) => {
            return Ok(Round::Cut(Cut {
                cause: Some(cause),
                iterations: 0,
                checked: Vec::new(),
            }))
        }
        other => other?,
    };
    if let Some(x) = req.warm_x {
        nlp.set_initial_x(x);
    }
    nlp.track_feasible(tol);
    let mut start = None;
    if req.check_start {
        let x0 = nlp.initial_x().to_vec();
        match candidate_until(&mut nlp, problem, kin, &x0, stop)? {
            Some(c) => start = Some(c),
            None => return cut(0, Vec::new()),
        }
    }
    let start_met =
        req.feasible_start_ends && start.as_ref().is_some_and(|s| s.max_violation <= tol);
    let result = run_ipopt(
        &mut nlp,
        problem,
        ctx.options,
        ctx.feasibility_only,
        if start_met { 0 } else { req.budget },
        observer,
    )?;
    let best_x = nlp.best_feasible().map(|(_, x)| x.to_vec());
    // The best feasible iterate is often Ipopt's last one (a converged solve): then it is
    // checked once and the last iterate is that check.
    let best_is_last = best_x.as_deref() == Some(result.x.as_slice());
    let seen = match best_x {
        // Unknown when a stop cut its check short: then not a candidate.
        Some(x) => candidate_until(&mut nlp, problem, kin, &x, stop)?,
        None => None,
    };
    let last = match seen.as_ref().filter(|_| best_is_last) {
        Some(c) => Some(c.clone()),
        None => candidate_until(&mut nlp, problem, kin, &result.x, stop)?,
    };
    let last = match last {
        Some(c) => c,
        None if has_best
            || seen.is_some()
            || start.as_ref().is_some_and(|s| s.max_violation <= tol) =>
        {
            return cut(result.iterations, start.into_iter().chain(seen).collect());
        }
        // Otherwise the last iterate is written, unchecked (its figures not known).
        None => Candidate::unchecked(&nlp, problem, kin),
    };
    let rows: HashSet<Pair> = nlp
        .constraints
        .rows
        .iter()
        .filter_map(|r| match *r {
            Row::Pair { pair, .. } => Some(pair),
            _ => None,
        })
        .collect();
    let stopped =
        result.status.is_stop() || stop.cause().is_some() || result.iterations >= req.budget;
    let converged = matches!(result.status, Status::Solved | Status::Feasible);
    let add = (req.generate && !stopped && (converged || !req.obstacles_only))
        .then(|| {
            let n_layout = nlp.num_layout_variables();
            let t = nlp.has_epigraph().then(|| &result.x[n_layout..]);
            pairs_to_add(ctx, &last.state, &rows, t, req.margin, req.obstacles_only)
        })
        .flatten();
    Ok(Round::Done(Box::new(Done {
        nlp,
        result,
        start,
        start_met,
        seen,
        last,
        rows,
        add,
        stopped,
    })))
}

/// The pairs to add after a round: `None` when no pair outside `rows` is violated at `state`
/// (with `t` the epigraph variables, when `J_d` has them), else the pairs
/// [`pairs::select`] chooses there among those outside `rows` (obstacle members only when
/// `obstacles_only`).
fn pairs_to_add(
    ctx: &Context<'_, '_>,
    state: &State,
    rows: &HashSet<Pair>,
    t: Option<&[f64]>,
    margin: f64,
    obstacles_only: bool,
) -> Option<Vec<Pair>> {
    let (kin, members) = (ctx.kin, ctx.members);
    let stop: &budget::StopCheck = &ctx.options.stop;
    let bound = |k: usize, i: usize, m: &pairs::PairMember| match t {
        Some(t) if m.object => t[k * kin.n_c + i],
        _ => 0.0,
    };
    let (near, lowest) = pairs::select(
        kin,
        members,
        &state.poses,
        margin,
        bound,
        false,
        |p| rows.contains(&p) || (obstacles_only && members[p.m as usize].object),
        &mut || stop.cause().is_some(),
    )
    .ok()?;
    (lowest < -ctx.problem.solver.tolerance).then_some(near)
}
