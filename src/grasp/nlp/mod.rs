//! The gripper design NLP, Problem (3.4) (thesis Secs. 3.1-3.5).
//!
//! ```text
//! min_{P, Theta, Gamma, T}  w J_P + sum_k J_G*[k](theta_E[k] - theta_O[k], t[k])      (3.4a)
//! s.t.  phi_j(p_i^{E_j}[k]) >= 0   for all j, k, i in M_j[k]                          (3.4b)
//!       0 <= t_i[k] <= 1,  gamma[k] >= 0
//! ```
//! With an edge margin `f` ([`GraspProblem::margin`]) the bounds on `t` are `f <= t_i[k] <= 1 - f`.
//! With `torque_robust`, `J_G*[k]` is replaced by the sum of Problem (3.5) at `w = [0, 0, +1]`
//! and `[0, 0, -1]` (Sec. 3.5.2), two free-preload QP workspaces per object.
//!
//! Variables per object (see [`points::VariableLayout`]): the effector pose `x_E, y_E,
//! theta_E`, the opening `gamma`, and the contacts' `t_i`.
//!
//! # Gauge freedoms
//! Without `J_P` the problem is invariant under (a) a common shift `s` of every jaw-frame point
//! (move every `p_E[k]` by `-R(theta_E[k]) s`: the contact points and the swept objects shift
//! together), and (b) a common change of every opening by `2 delta` (jaw 0's points move by
//! `+delta e_x`, jaw 1's by `-delta e_x`, each jaw's composite with them). `J_PC` as the thesis
//! writes it is *not* invariant: its centroid divides by the number of objects `N_t + 1`, not
//! by the number of points, so with two contacts per jaw per object it equals
//! `sum |p_i^{E_j}[k]|^2` and pulls the contacts towards the jaw frames' origins. So the gauge
//! is fixed ([`GraspSettings::fix_gauge`], default automatic) only when there is no `J_P`
//! term: then `x_E[0]`, `y_E[0]` and `gamma[0]` are held at their starting values (equal
//! bounds; Ipopt removes them), which loses no solution. `gamma >= 0` is a bound on every
//! object (a physical opening).
//!
//! # Failed evaluations
//! Where a grasp QP is infeasible the objective evaluation fails ([`EvalFailure`]), so Ipopt
//! backtracks (Sec. 3.4); starts must be QP-feasible (see [`crate::grasp::multistart`]).

mod cost_eval;
pub mod keepout;
pub mod nonpen;
pub mod points;
mod problem;
pub mod settings;
pub mod swept;
mod validity;

use std::time::Instant;

use crate::grasp::cost::{file_cost_terms, PlacementCost};
use crate::grasp::problem::GraspProblem;
use crate::grasp::qp::{GraspQp, Preload, QpSettings};
use crate::nlp::stall::BestFeasible;
use crate::nlp::{EvalFailure, EvalResult};

use self::keepout::keepout_polygon;
use self::nonpen::{KeepoutShapes, SweptScene};
use self::points::{contact_points, ContactPoint, VariableLayout, POSE_VARS};
pub use self::settings::{EvalStats, GraspNlpError, GraspSettings};

/// The largest object diameter (the sweep length's scale).
pub fn max_diameter(problem: &GraspProblem) -> f64 {
    problem
        .objects
        .iter()
        .map(|o| {
            let v = o.object.polygon.vertices();
            let mut d: f64 = 0.0;
            for a in v {
                for b in v {
                    d = d.max((a - b).norm());
                }
            }
            d
        })
        .fold(0.0, f64::max)
}

/// The largest of `violations` (`max(0, .)`), with a NaN counted as an infinite violation.
fn worst_violation(violations: impl Iterator<Item = f64>) -> f64 {
    violations.fold(0.0, |worst, v| {
        if v.is_nan() {
            f64::INFINITY
        } else {
            worst.max(v)
        }
    })
}

/// Problem (3.4) as an [`crate::nlp::NlpProblem`], with per-`x` caches of the cost and of the constraints.
pub struct GraspNlp<'p> {
    problem: &'p GraspProblem,
    layout: VariableLayout,
    /// One (Problem (3.1)) or two (Problem (3.5) at `+-` torque) workspaces per object.
    qps: Vec<Vec<GraspQp>>,
    /// The grasp metric of each workspace at `cost_x` (the terms of Eq. (3.4a)).
    metrics: Vec<Vec<f64>>,
    /// The object whose QP failed at the last failed cost evaluation: solved first.
    first_object: usize,
    terms: Vec<Box<dyn PlacementCost>>,
    start: Vec<f64>,
    fix_gauge: bool,
    max_metric: f64,
    sweep_length: f64,
    keepouts: Option<KeepoutShapes>,
    /// Per contact (global order): the other jaw's contacts (global indices), the extra
    /// Jacobian columns of its row when keep-outs are on.
    opposite: Vec<Vec<usize>>,
    /// The variable index of each contact's `t` (global contact order).
    t_of_global: Vec<usize>,
    own_g: Vec<f64>,
    own_rows: Vec<f64>,
    occlusion_offset: f64,
    /// Non-penetration rows per contact: 1 (the union of the other objects' sweeps) or `K - 1`
    /// (one per other object, [`GraspSettings::member_rows`]).
    rows_per_contact: usize,
    /// Dense row scratch, `4 K + 1 + M` entries.
    row: Vec<f64>,
    points: Vec<ContactPoint>,
    qp_grad: Vec<f64>,
    cost_x: Vec<f64>,
    cost_value: EvalResult<f64>,
    cost_grad: Vec<f64>,
    con_x: Vec<f64>,
    con_value: EvalResult<()>,
    con_g: Vec<f64>,
    /// Dense rows, `4 K + 1` entries per contact.
    con_rows: Vec<f64>,
    /// `max(0, -g)` over every row at `con_x` (all rows are `g >= 0`).
    con_violation: f64,
    /// Scratch for the `J_P` gradient (no allocation per evaluation).
    term_grad: Vec<f64>,
    /// Largest row violation for an evaluated point to count as feasible.
    constraint_tolerance: f64,
    /// The cheapest point evaluated so far whose rows are all within `constraint_tolerance`.
    best_x: Vec<f64>,
    best: BestFeasible,
    stats: EvalStats,
    /// Per object and QP workspace, the friction-cone rows held active
    /// ([`GraspNlp::hold_active_sets`]); `None`: the QPs themselves.
    held: Option<Vec<Vec<Vec<bool>>>>,
    /// Whether the held problem carries the validity rows ([`GraspNlp::set_held_validity`]).
    held_validity: bool,
    /// The validity rows at `con_x` (empty without them).
    valid_g: Vec<f64>,
    /// Their Jacobian, row by row: `theta_E` of the row's object, then its `t`.
    valid_rows: Vec<f64>,
    /// Per object and QP workspace, the QP's own solution where the active sets were held
    /// (the held systems' reference where they are singular).
    held_reference: Vec<Vec<Option<Vec<f64>>>>,
}

impl std::fmt::Debug for GraspNlp<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraspNlp")
            .field("variables", &self.layout.len())
            .field("sweep_length", &self.sweep_length)
            .finish_non_exhaustive()
    }
}

impl<'p> GraspNlp<'p> {
    /// The NLP of `problem` starting at `start` (see [`VariableLayout`]), with the problem's
    /// own `J_P` (`cost = "compact"`: [`crate::grasp::cost::CompactCost`]).
    ///
    /// # Errors
    /// [`GraspNlpError`] for a bad start length, no objects, or a QP that cannot be set up.
    pub fn new(
        problem: &'p GraspProblem,
        settings: &GraspSettings,
        start: Vec<f64>,
    ) -> Result<Self, GraspNlpError> {
        Self::with_cost_terms(problem, settings, start, file_cost_terms(problem))
    }

    /// As [`GraspNlp::new`] with explicit `J_P` terms (summed, then weighted by the problem's
    /// `cost_weight`) instead of the problem's `cost`.
    ///
    /// # Errors
    /// As [`GraspNlp::new`].
    pub fn with_cost_terms(
        problem: &'p GraspProblem,
        settings: &GraspSettings,
        start: Vec<f64>,
        terms: Vec<Box<dyn PlacementCost>>,
    ) -> Result<Self, GraspNlpError> {
        if problem.objects.is_empty() {
            return Err(GraspNlpError::NoObjects);
        }
        let layout = VariableLayout::new(problem);
        if start.len() != layout.len() {
            return Err(GraspNlpError::StartLength {
                expected: layout.len(),
                got: start.len(),
            });
        }
        let qps = build_qps(problem, &settings.qp)?;
        let fix_gauge = settings.fix_gauge.unwrap_or(terms.is_empty());
        let sweep_length = settings
            .sweep_length
            .unwrap_or(settings.sweep_factor * max_diameter(problem));
        let n = layout.len();
        let m: usize = problem
            .objects
            .iter()
            .map(|o| o.object.contacts.len())
            .sum();
        let k = problem.objects.len();
        let jaws: Vec<usize> = problem
            .objects
            .iter()
            .flat_map(|o| o.object.contacts.iter().map(|c| c.jaw.index()))
            .collect();
        let keepouts = settings.jaw_keepout.map(|ks| {
            let d = max_diameter(problem);
            [
                std::sync::Arc::new(keepout_polygon(&ks, 1.0, d, sweep_length)),
                std::sync::Arc::new(keepout_polygon(&ks, -1.0, d, sweep_length)),
            ]
        });
        let opposite: Vec<Vec<usize>> = jaws
            .iter()
            .map(|&j| {
                if keepouts.is_some() {
                    (0..m).filter(|&g| jaws[g] != j).collect()
                } else {
                    Vec::new()
                }
            })
            .collect();
        let t_of_global: Vec<usize> = (0..problem.objects.len())
            .flat_map(|k| (0..layout.contacts(k)).map(move |i| (k, i)))
            .map(|(k, i)| layout.t(k, i))
            .collect();
        let extra: usize = opposite.iter().map(Vec::len).sum();
        let max_contacts = problem
            .objects
            .iter()
            .map(|o| o.object.contacts.len())
            .max()
            .unwrap_or(0);
        let rows_per_contact = if settings.member_rows && keepouts.is_none() && k > 1 {
            k - 1
        } else {
            1
        };
        let metrics = qps.iter().map(|q| vec![0.0; q.len()]).collect();
        let mut nlp = Self {
            metrics,
            first_object: 0,
            rows_per_contact,
            problem,
            layout,
            qps,
            terms,
            start,
            fix_gauge,
            max_metric: f64::INFINITY,
            keepouts,
            opposite,
            t_of_global,
            own_g: vec![0.0; m],
            own_rows: vec![0.0; 5 * m],
            occlusion_offset: settings.occlusion_offset * max_diameter(problem),
            row: vec![0.0; POSE_VARS * k + 1 + m],
            sweep_length,
            points: Vec::with_capacity(m),
            qp_grad: vec![0.0; max_contacts + 1],
            cost_x: Vec::new(),
            cost_value: Err(EvalFailure::new("not evaluated")),
            cost_grad: vec![0.0; n],
            con_x: Vec::new(),
            con_value: Err(EvalFailure::new("not evaluated")),
            con_g: vec![0.0; m * rows_per_contact],
            con_rows: vec![0.0; m * rows_per_contact * (POSE_VARS * k + 1) + extra],
            con_violation: f64::INFINITY,
            term_grad: vec![0.0; n],
            constraint_tolerance: settings.constraint_tolerance,
            best_x: Vec::with_capacity(n),
            best: BestFeasible::new(),
            stats: EvalStats::default(),
            held: None,
            held_validity: false,
            valid_g: Vec::new(),
            valid_rows: Vec::new(),
            held_reference: Vec::new(),
        };
        // The metric cap relative to the start (Sec. 3.4; see `GraspSettings::metric_cap`):
        // no cap when some QP is infeasible at the start (it cannot be measured there).
        let at_start = nlp.object_metrics(&nlp.start.clone());
        nlp.max_metric = at_start
            .iter()
            .try_fold(0.0_f64, |m, q| q.map(|q| m.max(q)))
            .filter(|m| *m > 0.0 && m.is_finite())
            .map_or(f64::INFINITY, |m| settings.metric_cap * m);
        Ok(nlp)
    }

    /// The variable layout.
    pub fn layout(&self) -> &VariableLayout {
        &self.layout
    }

    /// The sweep length `L_s` in use.
    pub fn sweep_length(&self) -> f64 {
        self.sweep_length
    }

    /// Time and evaluation counts so far.
    pub fn stats(&self) -> EvalStats {
        EvalStats {
            qp_solves: self.qps.iter().flatten().map(GraspQp::solve_count).sum(),
            ..self.stats
        }
    }

    /// The grasp metric term of each object at `x` (for torque robustness the sum of both
    /// torque directions); `None` where a QP is infeasible.
    pub fn object_metrics(&mut self, x: &[f64]) -> Vec<Option<f64>> {
        let mut out = Vec::with_capacity(self.qps.len());
        for k in 0..self.qps.len() {
            let theta = x[self.layout.theta(k)] - self.problem.objects[k].pose.theta;
            let t0 = self.layout.t(k, 0);
            let t = &x[t0..t0 + self.layout.contacts(k)];
            let mut sum = Some(0.0);
            for qp in &mut self.qps[k] {
                sum = match (sum, qp.grasp_metric(theta, t)) {
                    (Some(s), Ok(v)) => Some(s + v),
                    _ => None,
                };
            }
            out.push(sum);
        }
        out
    }

    /// The largest violation at `x` of Eq. (3.3) exactly as the thesis writes it: `max(0,
    /// -phi_j(p))` with `phi_j` the signed distance to the union of *all* swept objects, the
    /// contact's own included (`+inf` when the swept shapes cannot be formed).
    pub fn max_violation(&mut self, x: &[f64]) -> f64 {
        contact_points(self.problem, &self.layout, x, &mut self.points);
        let keep = self.keepouts.as_ref().map(|k| (k, self.points.as_slice()));
        let Ok(scene) = SweptScene::build(self.problem, &self.layout, x, self.sweep_length, keep)
        else {
            return f64::INFINITY;
        };
        worst_violation(self.points.iter().map(|c| -scene.exact_distance(c)))
    }

    /// Own-edge visibility rows: `s_j (R(theta_O - theta_E) n_i)_x` and its derivative with
    /// respect to `theta_E`, `s_j (R(theta_O - theta_E) n_i)_y`.
    fn visibility<'a>(&'a self, x: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
        self.problem
            .objects
            .iter()
            .enumerate()
            .flat_map(move |(k, o)| {
                let phi = o.pose.theta - x[self.layout.theta(k)];
                let r = crate::geometry::rotation(phi);
                o.object.contacts.iter().map(move |c| {
                    let n = r * o.object.inward_normal(c.edge);
                    let s = c.jaw.closing_sign();
                    (s * n.x, s * n.y)
                })
            })
    }

    /// The contact points in their jaw frames at `x`.
    pub fn contact_points(&mut self, x: &[f64]) -> &[ContactPoint] {
        contact_points(self.problem, &self.layout, x, &mut self.points);
        &self.points
    }

    fn eval_constraints(&mut self, x: &[f64]) -> EvalResult<()> {
        if self.con_x.as_slice() == x {
            return self.con_value.clone();
        }
        self.con_x.clear();
        self.con_x.extend_from_slice(x);
        self.con_value = Err(EvalFailure::new("the evaluation did not finish"));
        self.con_violation = f64::INFINITY;
        self.con_value = self.compute_constraints(x);
        self.con_violation = if self.con_value.is_ok() {
            let rows = self
                .con_g
                .iter()
                .chain(&self.own_g)
                .chain(&self.valid_g)
                .map(|&v| -v);
            let visibility = self.visibility(x).map(|(v, _)| -v);
            worst_violation(rows.chain(visibility))
        } else {
            f64::INFINITY
        };
        self.con_value.clone()
    }

    fn compute_constraints(&mut self, x: &[f64]) -> EvalResult<()> {
        self.stats.constraint_evaluations += 1;
        let clock = Instant::now();
        contact_points(self.problem, &self.layout, x, &mut self.points);
        let keep = self.keepouts.as_ref().map(|k| (k, self.points.as_slice()));
        let scene = SweptScene::build(self.problem, &self.layout, x, self.sweep_length, keep)
            .map_err(|e| EvalFailure::new(format!("swept objects: {e}")))?;
        let width = POSE_VARS * self.problem.objects.len() + 1;
        let mut at = 0;
        let split = self.rows_per_contact > 1;
        for (r, c) in self.points.iter().enumerate() {
            if split {
                // One row per other object (`GraspSettings::member_rows`), in object order.
                let others = (0..self.problem.objects.len()).filter(|&o| o != c.object);
                for (i, o) in others.enumerate() {
                    let row = r * self.rows_per_contact + i;
                    self.con_g[row] = scene.member_distance(c, o, &mut self.row);
                    self.con_rows[at..at + width].copy_from_slice(&self.row[..width]);
                    at += width;
                }
                let mut own = [0.0; 5];
                self.own_g[r] = scene.own_distance(c, self.occlusion_offset, &mut own);
                self.own_rows[5 * r..5 * r + 5].copy_from_slice(&own);
                continue;
            }
            self.con_g[r] = scene.distance(c, &self.points, &mut self.row);
            self.con_rows[at..at + width].copy_from_slice(&self.row[..width]);
            at += width;
            for &g in &self.opposite[r] {
                self.con_rows[at] = self.row[width + g];
                at += 1;
            }
            let mut own = [0.0; 5];
            self.own_g[r] = scene.own_distance(c, self.occlusion_offset, &mut own);
            self.own_rows[5 * r..5 * r + 5].copy_from_slice(&own);
        }
        self.stats.geometry_seconds += clock.elapsed().as_secs_f64();
        self.compute_validity(x)
    }

    /// Keeps `x` as the best feasible point when its cost and its rows have both been
    /// evaluated, every row is within the tolerance, and the cost beats the best so far.
    /// Ipopt evaluates cost and constraints at every trial point, rejected ones included: any
    /// of them is a legitimate design, whatever the line search made of it.
    fn record_if_best(&mut self, x: &[f64]) {
        let Ok(cost) = self.cost_value else { return };
        // Written so that a NaN cost or violation is never taken.
        let better = cost < self.best.get() && self.con_violation <= self.constraint_tolerance;
        if !better
            || self.con_value.is_err()
            || self.cost_x.as_slice() != x
            || self.con_x.as_slice() != x
        {
            return;
        }
        self.best_x.clear();
        self.best_x.extend_from_slice(x);
        self.best.offer(cost);
    }

    /// The cheapest evaluated point whose constraint rows were all within the tolerance, and
    /// its cost (`None` before any). Re-check it with [`GraspNlp::max_violation`]: that measures
    /// Eq. (3.3) exactly, the rows measure the split form (module docs).
    pub fn best_feasible(&self) -> Option<(&[f64], f64)> {
        let cost = self.best.get();
        cost.is_finite().then_some((self.best_x.as_slice(), cost))
    }

    /// A handle on the best feasible cost, for a [`crate::nlp::stall::StallDetector`] watching
    /// the solve.
    pub fn best_feasible_handle(&self) -> BestFeasible {
        self.best.clone()
    }

    /// The friction-cone rows active at `x` in every QP (per object, per workspace; see
    /// [`crate::grasp::qp::GraspQp::active_set`]).
    ///
    /// # Errors
    /// The first object one of whose QPs cannot be solved at `x` (e.g. an infeasible grasp).
    pub fn active_sets(&mut self, x: &[f64]) -> Result<Vec<Vec<Vec<bool>>>, usize> {
        let mut out = Vec::with_capacity(self.qps.len());
        for k in 0..self.qps.len() {
            let theta = x[self.layout.theta(k)] - self.problem.objects[k].pose.theta;
            let t0 = self.layout.t(k, 0);
            let t = &x[t0..t0 + self.layout.contacts(k)];
            let mut sets = Vec::with_capacity(self.qps[k].len());
            for qp in &mut self.qps[k] {
                qp.solve(theta, t).map_err(|_| k)?;
                sets.push(qp.active_set().ok_or(k)?.to_vec());
            }
            out.push(sets);
        }
        Ok(out)
    }

    /// From now on the cost holds the QPs' active sets at `held` (from
    /// [`GraspNlp::active_sets`]): each grasp metric is that of the equality-constrained system
    /// of [`crate::grasp::qp::GraspQp::solve_fixed`], smooth where the QP's active set would
    /// change; `None` returns to the QPs themselves. The solve starts at `start`; the cached
    /// evaluations and the best feasible point are forgotten (the cost is another function).
    pub fn hold_active_sets(&mut self, held: Option<Vec<Vec<Vec<bool>>>>, start: &[f64]) {
        self.held = held;
        self.start.copy_from_slice(start);
        self.resize_validity(start);
        self.cost_x.clear();
        self.con_x.clear();
        self.best_x.clear();
        self.best = BestFeasible::new();
    }

    /// Switches between one non-penetration row per contact (the union of the other objects'
    /// sweeps) and one per contact and other object ([`GraspSettings::member_rows`]; ignored
    /// with jaw keep-outs or a single object). The feasible set is the same; the cached
    /// constraint evaluation is forgotten. For the next solve: Ipopt reads the row count anew.
    pub fn set_member_rows(&mut self, on: bool) {
        let k = self.problem.objects.len();
        self.rows_per_contact = if on && self.keepouts.is_none() && k > 1 {
            k - 1
        } else {
            1
        };
        let m = self.own_g.len();
        let extra: usize = self.opposite.iter().map(Vec::len).sum();
        self.con_g = vec![0.0; m * self.rows_per_contact];
        self.con_rows = vec![0.0; m * self.rows_per_contact * (POSE_VARS * k + 1) + extra];
        self.con_x.clear();
    }

    /// The gauge variables fixed at their start values (module docs).
    fn fixed(&self) -> [usize; 3] {
        [
            self.layout.pose(0),
            self.layout.pose(0) + 1,
            self.layout.gamma(0),
        ]
    }
}

fn build_qps(
    problem: &GraspProblem,
    settings: &QpSettings,
) -> Result<Vec<Vec<GraspQp>>, GraspNlpError> {
    problem
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let mk = |preload, wrench| {
                GraspQp::new(&o.object, problem.friction, preload, wrench, settings)
                    .map_err(|source| GraspNlpError::Qp { object: k, source })
            };
            if problem.torque_robust {
                // Sec. 3.5.2: Problem (3.5) at w = [0, 0, +1] and [0, 0, -1].
                Ok(vec![
                    mk(Preload::Free, [0.0, 0.0, 1.0])?,
                    mk(Preload::Free, [0.0, 0.0, -1.0])?,
                ])
            } else {
                Ok(vec![mk(Preload::Fixed(problem.preload), problem.wrench)?])
            }
        })
        .collect()
}
