//! The constraint families of Problem (2.3), evaluated over the state (poses and path lengths)
//! with their partial derivatives; [`crate::contact::nlp`] maps them to the NLP's variables.
//!
//! Rows, in this order:
//! 1. continuity (Eq. (2.1), (2.3b)), full parameterization only: for `k = 1..=N_t`, for each
//!    contact `i`, the two components of `p_i^E[k] - p_i^E[k-1] - s_i[k]/2 (d_i^E[k-1] +
//!    d_i^E[k]) = 0` (effector frame). Only a linearly independent subset of each step's rows
//!    is kept (chosen once, at the initial guess, see `kinematics::independent_continuity_rows`): with more
//!    contacts than DOFs (`N_c > N_d`) the others are redundant where the problem is
//!    consistent, and every row is still checked on the result;
//! 2. non-penetration (Eq. (2.2), (2.3c)) and obstacles (Eq. (2.3d)), one of two forms:
//!    - per pair (the default, `crate::contact::pairs`): `phi_m(p_i^E[k]) >= 0` for the chosen
//!      (point, member) pairs, each row depending on two poses only; with the proximity cost,
//!      `phi_m(p_i^E[k]) - t_i[k] >= 0` with the epigraph variable `t_i[k] >= 0` (Sec. 2.5.2's
//!      `J_d` written as `-sum t_i[k]`, smooth);
//!    - per point (the union form, for the smoothed first solve): `phi[k](p_i^E[k]) >= 0`, the
//!      signed distance to the composite `U_{j != k} Psi^E[j]`, and likewise for obstacles;
//!      declared dense in the poses;
//! 3. speed (Eq. (2.3e)), when `max_speed` is set and `x` or `y` may move, in the smooth squared
//!    form `|p_E[k] - p_E[k-1]|^2 <= (h[k] max_speed)^2`;
//! 4. turn rate (Eq. (2.3f)), when `max_turn_rate` is set and theta may move, as the linear
//!    two-sided row `-h[k] w <= theta_E[k] - theta_E[k-1] <= h[k] w`.

use std::sync::Arc;

use nalgebra::{Matrix2x3, Point2};

use crate::contact::kinematics::{continuity, Kinematics};
use crate::contact::layout::{pose_z, s_z, State};
use crate::contact::pairs::{pair_eval, Pair, PairMember};
use crate::contact::problem::ContactProblem;
use crate::geometry::composite::{Composite, Member, SdfQuery, SdfSettings};
use crate::geometry::Pose;

/// Pose blocks one row can carry: the query point's step plus every member a smoothed query
/// blends (`2 * MAX_BLEND_FEATURES`); other rows use at most two.
const MAX_POSE_BLOCKS: usize = 1 + 2 * crate::geometry::composite::MAX_BLEND_FEATURES;

/// The non-zero partial derivatives of one row over the state: up to [`MAX_POSE_BLOCKS`] pose
/// blocks `(step, d/d(x, y, theta))` (steps may repeat; blocks add), one path length, and the
/// epigraph variable (coefficient -1).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Partials {
    pub poses: [(usize, [f64; 3]); MAX_POSE_BLOCKS],
    pub n_pose: usize,
    pub s: Option<(usize, f64)>,
    pub epi: Option<usize>,
}

impl Default for Partials {
    fn default() -> Self {
        Self {
            poses: [(0, [0.0; 3]); MAX_POSE_BLOCKS],
            n_pose: 0,
            s: None,
            epi: None,
        }
    }
}

impl Partials {
    #[inline]
    fn clear(&mut self) {
        self.n_pose = 0;
        self.s = None;
    }

    #[inline]
    fn push_pose(&mut self, k: usize, g: [f64; 3]) {
        if self.n_pose < MAX_POSE_BLOCKS {
            self.poses[self.n_pose] = (k, g);
            self.n_pose += 1;
        }
    }

    /// Calls `f(z, d/dz)` for every non-zero state entry (not the epigraph variable).
    #[inline]
    pub(crate) fn for_each(&self, mut f: impl FnMut(usize, f64)) {
        for &(k, g) in &self.poses[..self.n_pose] {
            for (c, &v) in g.iter().enumerate() {
                if v != 0.0 {
                    f(pose_z(k, c), v);
                }
            }
        }
        if let Some((z, v)) = self.s {
            f(z, v);
        }
    }
}

/// One row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Row {
    /// Component `r` of contact `i`'s continuity residual between steps `k - 1` and `k`.
    Continuity { k: usize, i: usize, r: usize },
    /// A (point, member) pair, with the epigraph variable of `(k, i)` when `epi`.
    Pair { pair: Pair, epi: bool },
    /// The union form: contact `i` at step `k` against all other snapshots, or all obstacles.
    Union { k: usize, i: usize, obstacle: bool },
    /// The squared speed between steps `k - 1` and `k`.
    Speed { k: usize },
    /// The turn between steps `k - 1` and `k`.
    Turn { k: usize },
}

/// Which rows to build.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct RowSet {
    /// The kept continuity rows `(k, i, r)` (empty for the reduced parameterization).
    pub continuity: Vec<(usize, usize, usize)>,
    /// The pairs; `None` selects the union form with these settings.
    pub pairs: Result<Vec<Pair>, SdfSettings>,
    /// Whether pair rows of object members carry the epigraph variable of `J_d`.
    pub epigraph: bool,
    /// Whether pair rows of convex members use the largest edge-line distance instead of the
    /// exact signed distance (see [`PairMember::edge_lines`]).
    pub edge_lines: bool,
}

/// Every constraint row of one problem, with the cached values and partials of the last
/// evaluation.
#[derive(Debug)]
pub(crate) struct Constraints {
    pub kin: Arc<Kinematics>,
    n_t: usize,
    n_c: usize,
    max_speed: Option<f64>,
    max_turn: Option<f64>,
    h: Vec<f64>,
    pub members: Vec<PairMember>,
    objects: Option<Composite>,
    obstacles: Option<Composite>,
    n_obs: usize,
    pub rows: Vec<Row>,
    /// `g` of the last evaluation.
    pub values: Vec<f64>,
    /// Row partials of the last evaluation.
    pub partials: Vec<Partials>,
    /// Per `(k, i)` (`k * N_c + i`): `phi[k](p_i^E[k])` of the last evaluation (the smallest
    /// object-pair value in the pair form) and the row it comes from.
    phi: Vec<(f64, usize)>,
    /// The epigraph variables of the last evaluation.
    t: Vec<f64>,
}

/// `d (E^{-1} O) / d E` for the member pose of a snapshot: position rows from
/// `R(-theta_E) (p_O - p_E)`, angle row `theta_O - theta_E`.
#[inline]
fn member_pose_chain(e: &Pose, o_origin: &Point2<f64>, g: &[f64; 3]) -> [f64; 3] {
    let j: Matrix2x3<f64> = e.inverse_transform_point_jacobian(o_origin);
    [
        g[0] * j[(0, 0)] + g[1] * j[(1, 0)],
        g[0] * j[(0, 1)] + g[1] * j[(1, 1)],
        g[0] * j[(0, 2)] + g[1] * j[(1, 2)] - g[2],
    ]
}

/// The union-form composites of `problem` (object snapshots, then obstacle x step), posed at
/// the identity until [`set_union_poses`].
pub(crate) fn union_composites(
    problem: &ContactProblem,
    sdf: SdfSettings,
) -> (Composite, Option<Composite>) {
    let members = problem
        .steps
        .iter()
        .enumerate()
        .map(|(j, s)| Member {
            polygon: s.object.clone(),
            pose: s.pose,
            owner: j,
        })
        .collect();
    let n_obs = problem.obstacles.len();
    let obstacles = (n_obs > 0).then(|| {
        let polys: Vec<_> = problem
            .obstacles
            .iter()
            .map(|p| Arc::new(p.clone()))
            .collect();
        let mut members = Vec::with_capacity(n_obs * problem.steps.len());
        for j in 0..problem.steps.len() {
            for p in &polys {
                members.push(Member {
                    polygon: p.clone(),
                    pose: Pose::identity(),
                    owner: j,
                });
            }
        }
        Composite::with_settings(members, sdf)
    });
    (Composite::with_settings(members, sdf), obstacles)
}

/// Poses the union composites for the effector poses of `state`: snapshot `j` at
/// `E[j]^{-1} O[j]`, obstacles at `E[j]^{-1}`.
pub(crate) fn set_union_poses(
    kin: &Kinematics,
    state: &State,
    objects: &mut Composite,
    obstacles: Option<&mut Composite>,
    n_obs: usize,
) {
    objects.set_poses(
        state
            .poses
            .iter()
            .zip(&kin.object_poses)
            .map(|(e, ob)| e.inverse().compose(ob)),
    );
    if let Some(obs) = obstacles {
        obs.set_poses(
            state
                .poses
                .iter()
                .flat_map(|e| std::iter::repeat_n(e.inverse(), n_obs)),
        );
    }
}

impl Constraints {
    /// The rows `set` of `problem`.
    pub fn new(problem: &ContactProblem, kin: Arc<Kinematics>, set: &RowSet) -> Self {
        let n_t = problem.num_intervals();
        let n_c = problem.num_contacts();
        let dofs = problem.effector.dofs;
        let max_speed = problem.effector.max_speed.filter(|_| dofs.x || dofs.y);
        let max_turn = problem.effector.max_turn_rate.filter(|_| dofs.theta);
        let n_obs = problem.obstacles.len();
        let mut members = crate::contact::pairs::members(problem);
        if set.edge_lines {
            for m in &mut members {
                m.edge_lines = crate::contact::member_sdf::is_convex(&m.polygon);
            }
        }
        let mut rows: Vec<Row> = set
            .continuity
            .iter()
            .map(|&(k, i, r)| Row::Continuity { k, i, r })
            .collect();
        let (objects, obstacles) = match &set.pairs {
            Ok(pairs) => {
                rows.extend(pairs.iter().map(|&pair| Row::Pair {
                    pair,
                    epi: set.epigraph && members[pair.m as usize].object,
                }));
                (None, None)
            }
            Err(sdf) => {
                for obstacle in [false, true] {
                    if obstacle && n_obs == 0 {
                        continue;
                    }
                    for k in 0..=n_t {
                        for i in 0..n_c {
                            rows.push(Row::Union { k, i, obstacle });
                        }
                    }
                }
                let (o, b) = union_composites(problem, *sdf);
                (Some(o), b)
            }
        };
        if max_speed.is_some() {
            rows.extend((1..=n_t).map(|k| Row::Speed { k }));
        }
        if max_turn.is_some() {
            rows.extend((1..=n_t).map(|k| Row::Turn { k }));
        }
        let m = rows.len();
        Self {
            kin,
            n_t,
            n_c,
            max_speed,
            max_turn,
            h: problem.steps.iter().map(|s| s.h).collect(),
            members,
            objects,
            obstacles,
            n_obs,
            rows,
            values: vec![0.0; m],
            partials: vec![Partials::default(); m],
            phi: vec![(f64::INFINITY, usize::MAX); (n_t + 1) * n_c],
            t: Vec::new(),
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Row bounds.
    pub fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        for (r, row) in self.rows.iter().enumerate() {
            let (l, u) = match *row {
                Row::Continuity { .. } => (0.0, 0.0),
                Row::Pair { .. } | Row::Union { .. } => (0.0, f64::INFINITY),
                Row::Speed { k } => (
                    f64::NEG_INFINITY,
                    (self.h[k] * self.max_speed.unwrap_or(f64::INFINITY)).powi(2),
                ),
                Row::Turn { k } => {
                    let w = self.h[k] * self.max_turn.unwrap_or(f64::INFINITY);
                    (-w, w)
                }
            };
            lo[r] = l;
            hi[r] = u;
        }
    }

    /// Calls `f(z)` for every state entry row `r` can depend on anywhere (setup time).
    pub(crate) fn structure_z(&self, r: usize, mut f: impl FnMut(usize)) {
        let both = |f: &mut dyn FnMut(usize), a: usize, b: usize, cs: std::ops::Range<usize>| {
            for c in cs {
                f(pose_z(a, c));
                f(pose_z(b, c));
            }
        };
        match self.rows[r] {
            Row::Continuity { k, i, .. } => {
                both(&mut f, k - 1, k, 0..3);
                f(s_z(self.n_t, i, k));
            }
            Row::Pair { pair, .. } => both(
                &mut f,
                pair.k as usize,
                self.members[pair.m as usize].step,
                0..3,
            ),
            Row::Union { .. } => {
                for k in 0..=self.n_t {
                    for c in 0..3 {
                        f(pose_z(k, c));
                    }
                }
            }
            Row::Speed { k } => both(&mut f, k - 1, k, 0..2),
            Row::Turn { k } => both(&mut f, k - 1, k, 2..3),
        }
    }

    /// Evaluates every row and its partials at `state`; `t` are the epigraph variables
    /// (`k * N_c + i`), empty without them.
    pub(crate) fn eval(&mut self, state: &State, t: &[f64]) {
        let n_c = self.n_c;
        let kin = &*self.kin;
        if let Some(objects) = self.objects.as_mut() {
            set_union_poses(kin, state, objects, self.obstacles.as_mut(), self.n_obs);
        }
        self.phi.fill((f64::INFINITY, usize::MAX));
        self.t.clear();
        self.t.extend_from_slice(t);
        for (r, row) in self.rows.iter().enumerate() {
            let p = &mut self.partials[r];
            p.clear();
            p.epi = None;
            let value = match *row {
                Row::Continuity { k, i, r: c } => {
                    let ev = continuity(
                        kin,
                        &state.poses[k - 1],
                        &state.poses[k],
                        state.s(i, k),
                        i,
                        k,
                    );
                    p.push_pose(
                        k - 1,
                        [ev.d_prev[(c, 0)], ev.d_prev[(c, 1)], ev.d_prev[(c, 2)]],
                    );
                    p.push_pose(k, [ev.d_cur[(c, 0)], ev.d_cur[(c, 1)], ev.d_cur[(c, 2)]]);
                    p.s = Some((s_z(self.n_t, i, k), ev.d_s[c]));
                    ev.residual[c]
                }
                Row::Pair { pair, epi } => {
                    let member = &self.members[pair.m as usize];
                    let ev = pair_eval(kin, member, pair, &state.poses, false);
                    p.push_pose(member.step, ev.d_j);
                    p.push_pose(pair.k as usize, ev.d_k);
                    let ki = pair.k as usize * n_c + pair.i as usize;
                    if member.object && ev.value < self.phi[ki].0 {
                        self.phi[ki] = (ev.value, r);
                    }
                    if epi {
                        p.epi = Some(ki);
                        ev.value - t[ki]
                    } else {
                        ev.value
                    }
                }
                Row::Union { k, i, obstacle } => {
                    let e = &state.poses[k];
                    let q = kin.point_e(e, i, k);
                    let composite = if obstacle {
                        self.obstacles.as_ref()
                    } else {
                        self.objects.as_ref()
                    };
                    let Some(composite) = composite else {
                        continue;
                    };
                    let sdf = composite.signed_distance(&q, (!obstacle).then_some(k));
                    push_query_point(p, kin, e, i, k, &sdf);
                    let n_obs = self.n_obs;
                    sdf.for_each_pose_gradient(composite, |m, g| {
                        if obstacle {
                            let j = m / n_obs;
                            p.push_pose(
                                j,
                                member_pose_chain(&state.poses[j], &Point2::origin(), &g),
                            );
                        } else {
                            let ob = kin.object_poses[m];
                            p.push_pose(
                                m,
                                member_pose_chain(&state.poses[m], &Point2::new(ob.x, ob.y), &g),
                            );
                        }
                    });
                    if !obstacle {
                        self.phi[k * n_c + i] = (sdf.distance, r);
                    }
                    sdf.distance
                }
                Row::Speed { k } => {
                    let (a, b) = (&state.poses[k - 1], &state.poses[k]);
                    let (dx, dy) = (b.x - a.x, b.y - a.y);
                    p.push_pose(k, [2.0 * dx, 2.0 * dy, 0.0]);
                    p.push_pose(k - 1, [-2.0 * dx, -2.0 * dy, 0.0]);
                    dx * dx + dy * dy
                }
                Row::Turn { k } => {
                    p.push_pose(k, [0.0, 0.0, 1.0]);
                    p.push_pose(k - 1, [0.0, 0.0, -1.0]);
                    state.poses[k].theta - state.poses[k - 1].theta
                }
            };
            self.values[r] = value;
        }
    }

    /// The worst violation of each family over these rows at the last evaluation, continuity
    /// over every contact and step from `state` whatever the rows. (Non-penetration and
    /// obstacles cover only the rows present: the exact check is
    /// `crate::contact::exact`.)
    pub fn violations(&self, state: &State) -> Violations {
        let mut v = Violations {
            continuity: continuity_violation(&self.kin, state),
            ..Violations::default()
        };
        for (r, row) in self.rows.iter().enumerate() {
            let x = self.values[r];
            match *row {
                Row::Pair { pair, epi } => {
                    // The row with the epigraph variable says phi >= t >= 0; phi alone counts.
                    let ki = pair.k as usize * self.n_c + pair.i as usize;
                    let phi = if epi { x + self.t[ki] } else { x };
                    if self.members[pair.m as usize].object {
                        v.non_penetration = v.non_penetration.max(-phi);
                    } else {
                        v.obstacles = v.obstacles.max(-phi);
                    }
                }
                Row::Union { obstacle, .. } => {
                    if obstacle {
                        v.obstacles = v.obstacles.max(-x);
                    } else {
                        v.non_penetration = v.non_penetration.max(-x);
                    }
                }
                Row::Speed { k } => {
                    let s = self.max_speed.unwrap_or(f64::INFINITY);
                    v.rates = v.rates.max(x.max(0.0).sqrt() - self.h[k] * s);
                }
                Row::Turn { k } => {
                    let w = self.max_turn.unwrap_or(f64::INFINITY);
                    v.rates = v.rates.max(x.abs() - self.h[k] * w);
                }
                Row::Continuity { .. } => {}
            }
        }
        v
    }

    /// `phi[k](p_i^E[k])` of the last evaluation (`+inf` when no row covers the point).
    #[inline]
    pub fn phi(&self, i: usize, k: usize) -> f64 {
        self.phi[k * self.n_c + i].0
    }

    /// The partials of `phi[k](p_i^E[k])` of the last evaluation (those of its row).
    #[inline]
    pub(crate) fn phi_partials(&self, i: usize, k: usize) -> Option<&Partials> {
        let r = self.phi[k * self.n_c + i].1;
        (r != usize::MAX).then(|| &self.partials[r])
    }
}

/// The largest continuity residual norm over every contact and step of `state`.
pub(crate) fn continuity_violation(kin: &Kinematics, state: &State) -> f64 {
    let mut worst = 0.0f64;
    for k in 1..=kin.n_t {
        for i in 0..kin.n_c {
            let ev = continuity(
                kin,
                &state.poses[k - 1],
                &state.poses[k],
                state.s(i, k),
                i,
                k,
            );
            worst = worst.max(ev.residual.norm());
        }
    }
    worst
}

/// `d phi / d E[k]` through the query point `p_i^E[k]`.
#[inline]
fn push_query_point(
    p: &mut Partials,
    kin: &Kinematics,
    e: &Pose,
    i: usize,
    k: usize,
    sdf: &SdfQuery,
) {
    let g = sdf.gradient_point();
    let j = kin.point_e_jacobian(e, i, k);
    p.push_pose(
        k,
        [
            g.x * j[(0, 0)] + g.y * j[(1, 0)],
            g.x * j[(0, 1)] + g.y * j[(1, 1)],
            g.x * j[(0, 2)] + g.y * j[(1, 2)],
        ],
    );
}

/// The worst violation of each constraint family (0 when satisfied).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Violations {
    /// The largest continuity residual norm `|c_i[k]|` (Eq. (2.1)).
    pub continuity: f64,
    /// The largest `-phi[k](p_i^E[k])` (Eq. (2.2)).
    pub non_penetration: f64,
    /// The largest `-phi_Omega(p_i^E[k])` (Eq. (2.3d)).
    pub obstacles: f64,
    /// The largest rate-limit excess, `|p_E[k] - p_E[k-1]| - h[k] max_speed` or
    /// `|theta_E[k] - theta_E[k-1]| - h[k] max_turn_rate` (Eq. (2.3e), (2.3f)).
    pub rates: f64,
}

impl Violations {
    /// The largest of the four, `max_violation` of the solution file.
    pub fn max(&self) -> f64 {
        self.continuity
            .max(self.non_penetration)
            .max(self.obstacles)
            .max(self.rates)
            .max(0.0)
    }
}
