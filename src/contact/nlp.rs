//! Problem (2.3) assembled as an [`NlpProblem`](crate::nlp::NlpProblem) for either parameterization.
//!
//! Variables: the layout's (see [`crate::contact::layout`]), then, when the cost has the
//! proximity term `J_d` and non-penetration is written per pair, the epigraph variables
//! `t_i[k] >= 0` (`k * N_c + i`): `J_d = -sum phi[k](p_i^E[k])` becomes `-sum t_i[k]` with
//! `t_i[k] <= phi_m(p_i^E[k])` for every pair row of that point (Sec. 2.5.2), a linear cost.
//!
//! One evaluation per distinct `x`: the layout maps `x` to the state, then every row is
//! evaluated with its partials and cached; `f`, `grad f`, `g` and the Jacobian at that `x` all
//! read the cache. The Jacobian is assembled row by row in a preallocated dense scratch row
//! (only the row's declared columns are touched), so evaluation allocates nothing.
//!
//! Second derivatives (`crate::contact::hessian`): in the full parameterization, with the pair
//! rows and only built-in cost terms, the exact Hessian of the Lagrangian is provided; else
//! (the reduced map, the union form, a user [`CostFunction`]) Ipopt's limited-memory
//! quasi-Newton approximation is used.

use std::sync::Arc;

use crate::contact::budget::{StopCause, StopCheck};
use crate::contact::constraints::{Constraints, Row, RowSet, Violations};
use crate::contact::costs::{builtin, CostContext, CostFunction};
use crate::contact::guess::{dof_list, initial_poses, with_path_lengths};
use crate::contact::hessian::HessianMap;
use crate::contact::kinematics::{independent_continuity_rows, Kinematics};
use crate::contact::layout::{
    num_state, FullLayout, Layout, LayoutError, ReducedLayout, ReducedOptions, State,
};
use crate::contact::pairs::{self, Pair};
use crate::contact::problem::{ContactProblem, CostKind, Parameterization};
use crate::contact::ContactError;
use crate::geometry::composite::{SdfSettings, Smoothing};
use crate::nlp::{EvalFailure, EvalResult};

mod problem;

/// How to build the NLP.
#[derive(Debug, Clone, PartialEq)]
pub struct NlpSettings {
    /// The parameterization; `Auto` resolves with [`resolve_parameterization`].
    pub parameterization: Parameterization,
    /// Settings of the reduced parameterization (also used by the projection of the guess).
    pub reduced: ReducedOptions,
    /// Make the initial guess continuity-feasible (see the `contact::guess` module).
    pub project_initial_guess: bool,
    /// Signed-distance settings: exact (the default) writes non-penetration and obstacles per
    /// (point, member) pair; a smoothing writes them in the union form with the smoothed
    /// composite SDF (one row per point, dense in the poses).
    pub sdf: SdfSettings,
    /// The pairs of the pair form; `None` chooses them at the initial point (every pair within
    /// [`pair_margin`] of the problem, and each point's nearest snapshot).
    pub pairs: Option<Vec<(usize, usize, usize)>>,
    /// Provide the exact Hessian when it is available (see the module docs). Default `true`.
    pub exact_hessian: bool,
    /// Write non-penetration in the union form even with the exact SDF (the formulation
    /// before the pair rows; the solve's last fallback). Default `false`.
    pub union_form: bool,
    /// Pair rows of convex members as the largest edge-line distance instead of the exact
    /// signed distance: the same zero set and sign, piecewise affine (the first phase of a
    /// solve from coinciding snapshots, docs/contact-solver.md). Default `false`.
    pub edge_lines: bool,
    /// Polled while the pairs are chosen: when it fires, [`ContactNlp::new`] ends with
    /// [`ContactError::Stopped`]. Default: never.
    pub stop: StopCheck,
}

impl Default for NlpSettings {
    fn default() -> Self {
        Self {
            parameterization: Parameterization::Auto,
            reduced: ReducedOptions::default(),
            project_initial_guess: true,
            sdf: SdfSettings::default(),
            pairs: None,
            exact_hessian: true,
            union_form: false,
            edge_lines: false,
            stop: StopCheck::default(),
        }
    }
}

/// The parameterization `Auto` means for a problem: full, whose exact Hessian makes it
/// converge in the fewest iterations on every example (see docs/contact-solver.md; the
/// reduced map couples every step to all earlier ones and has no exact Hessian here).
pub fn resolve_parameterization(
    _problem: &ContactProblem,
    p: Parameterization,
) -> Parameterization {
    match p {
        Parameterization::Auto => Parameterization::Full,
        other => other,
    }
}

/// The margin within which a (point, member) pair becomes a row: 0.6 of the largest object's
/// enclosing radius (a length of the problem's own, no hidden scale). The first round then
/// already holds the pairs the motion brings into contact: with a fifth of it, box tipping
/// took 7 constraint-generation rounds and 451 iterations, with 0.6 one round and 54
/// (2026-12-16, the sweep in docs/contact-solver.md).
pub fn pair_margin(problem: &ContactProblem) -> f64 {
    let r = problem
        .steps
        .iter()
        .map(|s| crate::contact::member_sdf::bounding_circle(&s.object).1)
        .fold(0.0, f64::max);
    0.6 * r
}

/// Whether continuity (2.1) leaves no free variable per step: at least as many contacts as
/// DOFs (`N_c >= N_d`, each contact's two rows against its one path length), so that the
/// motion is determined by the start where the rows are consistent.
pub(crate) fn continuity_determined(problem: &ContactProblem) -> bool {
    problem.num_contacts() >= problem.effector.dofs.count()
}

/// The most (point, member) pair rows an NLP may have (about 1 GB of rows, Jacobian and
/// Hessian slots).
pub const MAX_PAIR_ROWS: usize = 4_000_000;

/// The most entries of the reduced parameterization's dense `dz/dx` (8 bytes each).
pub const MAX_REDUCED_ENTRIES: usize = 50_000_000;

/// The first pairs at `poses`: per point, those of [`pairs::select`] within `margin` and the
/// nearest object snapshot, sorted. When `determined` (continuity leaves no free variable per
/// step, `N_c >= N_d`, [`continuity_determined`]) and every snapshot coincides at `poses`, at
/// most [`pairs::COINCIDING_PAIRS_PER_POINT`] by slack and as many by time.
///
/// # Errors
/// [`ContactError::TooLarge`] past [`MAX_PAIR_ROWS`]; [`ContactError::Stopped`] when `stop`
/// fires.
pub(crate) fn select_pairs(
    kin: &Kinematics,
    members: &[pairs::PairMember],
    poses: &[crate::geometry::Pose],
    margin: f64,
    determined: bool,
    stop: &StopCheck,
) -> Result<Vec<Pair>, ContactError> {
    let mut cause = None;
    let mut poll = || {
        cause = stop.cause();
        cause.is_some()
    };
    // Fewer pairs per point where every snapshot coincides and continuity leaves no free
    // variable per step (`COINCIDING_PAIRS_PER_POINT`).
    let cap = if determined && pairs::all_snapshots_coincide(members, poses) {
        pairs::COINCIDING_PAIRS_PER_POINT
    } else {
        pairs::PAIRS_PER_POINT
    };
    let selected = pairs::select_capped(
        kin,
        members,
        poses,
        margin,
        |_, _, _| 0.0,
        true,
        |_| false,
        &mut poll,
        cap,
    );
    let Ok((out, _)) = selected else {
        return Err(ContactError::Stopped(
            cause.unwrap_or(StopCause::Interrupted),
        ));
    };
    if out.len() > MAX_PAIR_ROWS {
        return Err(ContactError::TooLarge {
            what: "the number of (point, member) pair rows",
            size: out.len(),
            limit: MAX_PAIR_ROWS,
        });
    }
    Ok(out)
}

/// The contact-trajectory NLP.
pub struct ContactNlp<'p> {
    problem: &'p ContactProblem,
    layout: Layout,
    pub(crate) constraints: Constraints,
    costs: Vec<(f64, Box<dyn CostFunction>)>,
    extra: Vec<(f64, &'p dyn CostFunction)>,
    /// The weight of `J_d` carried by the epigraph variables (0 without them).
    epi_weight: f64,
    n_layout: usize,
    n_epi: usize,
    x0: Vec<f64>,
    cached_x: Vec<f64>,
    valid: bool,
    grad_z: Vec<f64>,
    row_start: Vec<usize>,
    cols: Vec<usize>,
    row_buf: Vec<f64>,
    hessian: Option<HessianMap>,
    dropped_continuity: usize,
    /// When set, the tolerance within which every evaluated point is tested against the
    /// NLP's rows, the feasible one of lowest cost kept in `best_x` (preallocated).
    track: Option<f64>,
    best_x: Vec<f64>,
    best_f: f64,
}

impl<'p> ContactNlp<'p> {
    /// Builds the NLP of `problem` with the built-in cost terms plus `extra` (weighted user
    /// terms).
    ///
    /// # Errors
    /// [`ContactError::InitialGuessLength`] for a malformed `initial_guess`,
    /// [`ContactError::Layout`] when the reduced parameterization cannot be built.
    pub fn new(
        problem: &'p ContactProblem,
        settings: &NlpSettings,
        extra: Vec<(f64, &'p dyn CostFunction)>,
    ) -> Result<Self, ContactError> {
        let kin = Arc::new(Kinematics::new(problem));
        let n_t = problem.num_intervals();
        let n_c = problem.num_contacts();
        let dofs = dof_list(problem);
        let start = problem.effector.start;
        let fix_start = problem.effector.fix_start;
        let guess = initial_poses(problem).ok_or(ContactError::InitialGuessLength {
            expected: n_t + 1,
            got: problem.solver.initial_guess.as_ref().map_or(0, |g| g.len()),
        })?;
        let param = resolve_parameterization(problem, settings.parameterization);
        let (layout, x0) = match param {
            Parameterization::Reduced => {
                let nx =
                    if fix_start { 0 } else { dofs.len() } + n_t * dofs.len().saturating_sub(n_c);
                let entries = num_state(n_t, n_c).saturating_mul(nx);
                if entries > MAX_REDUCED_ENTRIES {
                    return Err(ContactError::TooLarge {
                        what: "the reduced parameterization's dense dz/dx (entries)",
                        size: entries,
                        limit: MAX_REDUCED_ENTRIES,
                    });
                }
                if dofs.len() == n_c && fix_start {
                    return Err(ContactError::Layout(LayoutError::NoFreeVariables {
                        n_d: dofs.len(),
                        n_c,
                    }));
                }
                let (l, x) = ReducedLayout::new(
                    kin.clone(),
                    &dofs,
                    start,
                    fix_start,
                    &guess,
                    &settings.reduced,
                )?;
                (Layout::Reduced(l), x)
            }
            _ => {
                let mut state: State = with_path_lengths(&kin, guess.clone());
                if settings.project_initial_guess && dofs.len() >= n_c {
                    if let Ok((l, _)) = ReducedLayout::new(
                        kin.clone(),
                        &dofs,
                        start,
                        fix_start,
                        &guess,
                        &settings.reduced,
                    ) {
                        state = l.state().clone();
                    }
                }
                let l = FullLayout::new(&dofs, fix_start, state.clone());
                let x = l.x_of(&state);
                (Layout::Full(l), x)
            }
        };
        let state0 = layout.state().clone();
        let pair_form = settings.sdf.smoothing == Smoothing::None && !settings.union_form;
        let epi_weight: f64 = if pair_form {
            problem
                .cost
                .iter()
                .filter(|t| matches!(t.kind, CostKind::Proximity))
                .map(|t| t.weight)
                .sum()
        } else {
            0.0
        };
        let epigraph = epi_weight > 0.0;
        let continuity_rows = if layout.is_full() {
            independent_continuity_rows(&kin, &dofs, &state0)
        } else {
            Vec::new()
        };
        let dropped_continuity = if layout.is_full() {
            2 * n_c * n_t - continuity_rows.len()
        } else {
            0
        };
        let members = pairs::members(problem);
        let pair_list = if !pair_form {
            None
        } else {
            Some(match &settings.pairs {
                Some(list) => list
                    .iter()
                    .map(|&(k, i, m)| Pair {
                        k: k as u32,
                        i: i as u32,
                        m: m as u32,
                    })
                    .collect(),
                None => select_pairs(
                    &kin,
                    &members,
                    &state0.poses,
                    pair_margin(problem),
                    continuity_determined(problem),
                    &settings.stop,
                )?,
            })
        };
        let set = RowSet {
            continuity: continuity_rows,
            pairs: pair_list.ok_or(settings.sdf),
            epigraph,
            edge_lines: settings.edge_lines,
        };
        let mut constraints = Constraints::new(problem, kin, &set);
        let costs = problem
            .cost
            .iter()
            .filter(|t| !(epigraph && matches!(t.kind, CostKind::Proximity)))
            .map(|t| (t.weight, builtin(&t.kind)))
            .collect();
        let n_layout = layout.num_variables();
        let n_epi = if epigraph { (n_t + 1) * n_c } else { 0 };
        let nx = n_layout + n_epi;
        let mut x0 = x0;
        if epigraph {
            // t_i[k] starts at its point's smallest pair value (0 when inside).
            constraints.eval(&state0, &vec![0.0; n_epi]);
            for ki in 0..n_epi {
                let (k, i) = (ki / n_c, ki % n_c);
                let phi = constraints.phi(i, k);
                x0.push(if phi.is_finite() { phi.max(0.0) } else { 0.0 });
            }
        }
        // The Jacobian's structure: per row, the union of the columns of every state entry
        // it can depend on, and the row's epigraph variable.
        let mut mark = vec![usize::MAX; nx];
        let mut row_start = Vec::with_capacity(constraints.len() + 1);
        let mut cols = Vec::new();
        let mut scratch = Vec::new();
        for r in 0..constraints.len() {
            row_start.push(cols.len());
            constraints.structure_z(r, |z| {
                scratch.clear();
                layout.z_columns(z, &mut scratch);
                for &j in &scratch {
                    if mark[j] != r {
                        mark[j] = r;
                        cols.push(j);
                    }
                }
            });
            if let Row::Pair { pair, epi: true } = constraints.rows[r] {
                cols.push(n_layout + pair.k as usize * n_c + pair.i as usize);
            }
            let start = *row_start.last().unwrap_or(&0);
            cols[start..].sort_unstable();
        }
        row_start.push(cols.len());
        let hessian = match &layout {
            Layout::Full(l) if settings.exact_hessian && extra.is_empty() && pair_form => {
                Some(HessianMap::new(problem, &constraints, l))
            }
            _ => None,
        };
        let nz = num_state(n_t, n_c);
        Ok(Self {
            problem,
            layout,
            constraints,
            costs,
            extra,
            epi_weight,
            n_layout,
            n_epi,
            x0,
            cached_x: Vec::new(),
            valid: false,
            grad_z: vec![0.0; nz],
            row_start,
            cols,
            row_buf: vec![0.0; nx],
            hessian,
            dropped_continuity,
            track: None,
            best_x: Vec::with_capacity(nx),
            best_f: f64::INFINITY,
        })
    }

    /// The parameterization in use.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The starting point.
    pub fn initial_x(&self) -> &[f64] {
        &self.x0
    }

    /// Continuity rows left out as redundant at the initial guess (see the constraints
    /// module); they are still checked on the result.
    pub fn dropped_continuity_rows(&self) -> usize {
        self.dropped_continuity
    }

    /// Whether the exact Hessian is provided.
    pub fn has_exact_hessian(&self) -> bool {
        self.hessian.is_some()
    }

    /// Evaluates everything at `x` unless it is cached.
    ///
    /// # Errors
    /// An [`EvalFailure`] when the reduced continuity solve fails at `x`.
    pub fn evaluate(&mut self, x: &[f64]) -> EvalResult<()> {
        if self.valid && self.cached_x.as_slice() == x {
            return Ok(());
        }
        self.valid = false;
        self.layout
            .set_x(&x[..self.n_layout])
            .map_err(|e| EvalFailure::new(e.to_string()))?;
        self.constraints
            .eval(self.layout.state(), &x[self.n_layout..]);
        self.cached_x.clear();
        self.cached_x.extend_from_slice(x);
        self.valid = true;
        if let Some(tol) = self.track {
            if self.violations().max() <= tol {
                let f = self.cost_at(None);
                if f < self.best_f {
                    self.best_f = f;
                    self.best_x.clear();
                    self.best_x.extend_from_slice(x);
                }
            }
        }
        Ok(())
    }

    /// Keeps the lowest-cost evaluated point whose rows hold within `tol` (see
    /// [`ContactNlp::best_feasible`]).
    pub(crate) fn track_feasible(&mut self, tol: f64) {
        self.track = Some(tol);
    }

    /// The lowest-cost evaluated point whose rows held (when tracking), with its cost.
    pub(crate) fn best_feasible(&self) -> Option<(f64, &[f64])> {
        (!self.best_x.is_empty()).then_some((self.best_f, self.best_x.as_slice()))
    }

    /// The state at the last evaluated `x`.
    pub fn state(&self) -> &State {
        self.layout.state()
    }

    /// The worst violation of each family over the NLP's rows at the last evaluated `x`
    /// (continuity over every row, kept or not).
    pub fn violations(&self) -> Violations {
        self.constraints.violations(self.layout.state())
    }

    /// The cost at the last evaluated `x`, with the NLP's own `phi` (or, with `exact_phi`, the
    /// exact union values `k * N_c + i`).
    pub(crate) fn cost_at(&self, exact_phi: Option<&[f64]>) -> f64 {
        let mut ctx = CostContext::new(self.problem, self.layout.state(), &self.constraints);
        if let Some(phi) = exact_phi {
            ctx = ctx.with_exact_phi(phi);
        }
        let mut v = 0.0;
        for (w, t) in &self.costs {
            v += w * t.value(&ctx);
        }
        for (w, t) in &self.extra {
            v += w * t.value(&ctx);
        }
        if self.epi_weight > 0.0 {
            match exact_phi {
                // The reported J_d: the exact union values.
                Some(phi) => v -= self.epi_weight * phi.iter().sum::<f64>(),
                None => v -= self.epi_weight * self.cached_x[self.n_layout..].iter().sum::<f64>(),
            }
        }
        v
    }

    /// Whether `J_d` is carried by epigraph variables.
    pub(crate) fn has_epigraph(&self) -> bool {
        self.n_epi > 0
    }

    /// Replaces the starting point.
    pub(crate) fn set_initial_x(&mut self, x: Vec<f64>) {
        if x.len() == self.x0.len() {
            self.x0 = x;
        }
    }

    /// The number of layout variables (before the epigraph variables).
    pub(crate) fn num_layout_variables(&self) -> usize {
        self.n_layout
    }
}
