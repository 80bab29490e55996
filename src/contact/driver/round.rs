//! One constraint-generation round, shared by the main loop and the relaxed solve
//! ([`super::relaxed`]): the NLP of the given pair rows, its warm start, one Ipopt run, the
//! exact checks of the points it leaves (the start, the best feasible iterate, the last
//! iterate) and the pairs to add at the last one.

use std::collections::{HashMap, HashSet};

use super::candidate::{run_ipopt_from, StartDuals};
use super::{candidate_until, Candidate};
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
    /// Ipopt's start instead of the NLP's own initial point, and its multipliers.
    pub warm_x: Option<Warm>,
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

/// A row's identity across rounds: the same key is the same constraint of the problem (a
/// pair row is its pair, with or without the epigraph variable, exact or edge-lines).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum RowKey {
    Continuity(usize, usize, usize),
    Pair(Pair),
    Union(usize, usize, bool),
    Speed(usize),
    Turn(usize),
}

impl RowKey {
    fn of(row: &Row) -> Self {
        match *row {
            Row::Continuity { k, i, r } => Self::Continuity(k, i, r),
            Row::Pair { pair, .. } => Self::Pair(pair),
            Row::Union { k, i, obstacle } => Self::Union(k, i, obstacle),
            Row::Speed { k } => Self::Speed(k),
            Row::Turn { k } => Self::Turn(k),
        }
    }
}

/// Ipopt's multipliers at the end of a round, by row: the next round's start for the rows
/// that persist (a warm start, [`StartDuals`]).
pub(super) struct RoundDuals {
    lambda: HashMap<RowKey, f64>,
    z_lower: Vec<f64>,
    z_upper: Vec<f64>,
    mu: f64,
}

impl RoundDuals {
    fn of(nlp: &ContactNlp<'_>, result: &SolveResult) -> Self {
        Self {
            lambda: nlp
                .constraints
                .rows
                .iter()
                .zip(&result.lambda)
                .map(|(r, &l)| (RowKey::of(r), l))
                .collect(),
            z_lower: result.z_lower.clone(),
            z_upper: result.z_upper.clone(),
            mu: result.mu,
        }
    }

    /// The multipliers for `nlp`'s rows: a persisting row's own, 0 for a new one; `None`
    /// when the variables differ in number or no barrier parameter was reported.
    fn for_rows(&self, nlp: &ContactNlp<'_>) -> Option<StartDuals> {
        let n = crate::nlp::NlpProblem::num_variables(nlp);
        (self.z_lower.len() == n && self.z_upper.len() == n && self.mu.is_finite()).then(|| {
            StartDuals {
                lambda: nlp
                    .constraints
                    .rows
                    .iter()
                    .map(|r| self.lambda.get(&RowKey::of(r)).copied().unwrap_or(0.0))
                    .collect(),
                z_lower: self.z_lower.clone(),
                z_upper: self.z_upper.clone(),
                mu: self.mu,
            }
        })
    }
}

/// A round's warm start: Ipopt's primal start (`None`: the NLP's own initial point) and the
/// multipliers of the round before.
pub(super) struct Warm {
    pub x: Option<Vec<f64>>,
    pub duals: Option<RoundDuals>,
}

impl Warm {
    /// The multipliers only (the NLP's own initial point).
    pub(super) fn duals_only(self) -> Self {
        Self { x: None, ..self }
    }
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
    /// Ipopt's last iterate and multipliers, to warm-start the next round from.
    pub warm: Warm,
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
    let mut duals = None;
    if let Some(warm) = req.warm_x {
        if let Some(x) = warm.x {
            nlp.set_initial_x(x);
        }
        duals = warm.duals.and_then(|d| d.for_rows(&nlp));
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
    let result = run_ipopt_from(
        &mut nlp,
        problem,
        ctx.options,
        ctx.feasibility_only,
        if start_met { 0 } else { req.budget },
        observer,
        duals.as_ref(),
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
    let warm = Warm {
        x: Some(result.x.clone()),
        duals: Some(RoundDuals::of(&nlp, &result)),
    };
    Ok(Round::Done(Box::new(Done {
        warm,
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
