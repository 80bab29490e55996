//! The constraint families of Problem (2.3), evaluated over the state (poses and path lengths)
//! with their partial derivatives; [`crate::contact::nlp`] maps them to the NLP's variables.
//!
//! Rows, in this order:
//! 1. continuity (Eq. (2.1), (2.3b)), full parameterization only: for `k = 1..=N_t`, for each
//!    contact `i`, the two components of `p_i^E[k] - p_i^E[k-1] - s_i[k]/2 (d_i^E[k-1] +
//!    d_i^E[k]) = 0` (effector frame);
//! 2. non-penetration (Eq. (2.2), (2.3c)): for `k = 0..=N_t`, for each `i`, `phi[k](p_i^E[k]) >=
//!    0`, the exact signed distance to the composite `U_{j != k} Psi^E[j]` (one composite member
//!    per step `j`, posed `E[j]^{-1} O[j]`, queried without owner `k`);
//! 3. obstacles (Eq. (2.3d)), when there are any: for each `k`, `i`, the signed distance of
//!    `p_i^E[k]` to `U_j Omega^E[j]` (members obstacle x step, posed `E[j]^{-1}`) `>= 0`;
//! 4. speed (Eq. (2.3e)), when `max_speed` is set and `x` or `y` may move, in the smooth squared
//!    form `|p_E[k] - p_E[k-1]|^2 <= (h[k] max_speed)^2` (same feasible set; the square has an
//!    exact derivative everywhere, the norm has none at zero motion);
//! 5. turn rate (Eq. (2.3f)), when `max_turn_rate` is set and theta may move, as the linear
//!    two-sided row `-h[k] w <= theta_E[k] - theta_E[k-1] <= h[k] w`.
//!
//! Declared sparsity: continuity, speed and turn rows touch two consecutive poses (and
//! `s_i[k]`). A signed-distance row depends on `E[k]` through the query point and on the pose
//! of whichever step's snapshot owns the closest feature (two at a crossing of the union's
//! boundary). Any step can own it as the motion changes, so these rows are declared dense in
//! every pose (what is true); the values have at most three non-zero pose blocks.

use std::sync::Arc;

use nalgebra::{Matrix2x3, Point2};

use crate::contact::kinematics::{continuity, Kinematics};
use crate::contact::layout::{pose_z, s_z, State};
use crate::contact::problem::ContactProblem;
use crate::geometry::composite::{Composite, Member, SdfQuery, SdfSettings};
use crate::geometry::Pose;

/// Pose blocks one row can carry: the query point's step plus every member a smoothed query
/// blends (`2 * MAX_BLEND_FEATURES`); exact queries use at most three.
const MAX_POSE_BLOCKS: usize = 1 + 2 * crate::geometry::composite::MAX_BLEND_FEATURES;

/// The non-zero partial derivatives of one row over the state: up to [`MAX_POSE_BLOCKS`] pose
/// blocks `(step, d/d(x, y, theta))` (steps may repeat; blocks add) and one path length.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Partials {
    pub poses: [(usize, [f64; 3]); MAX_POSE_BLOCKS],
    pub n_pose: usize,
    pub s: Option<(usize, f64)>,
}

impl Default for Partials {
    fn default() -> Self {
        Self {
            poses: [(0, [0.0; 3]); MAX_POSE_BLOCKS],
            n_pose: 0,
            s: None,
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

    /// Calls `f(z, d/dz)` for every non-zero entry.
    #[inline]
    pub fn for_each(&self, mut f: impl FnMut(usize, f64)) {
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

/// Row offsets of each family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Offsets {
    pub continuity: usize,
    pub non_penetration: usize,
    pub obstacles: usize,
    pub speed: usize,
    pub turn: usize,
    pub total: usize,
}

/// Every constraint family of one problem, with the composites and the cached values and
/// partials of the last evaluation.
#[derive(Debug)]
pub(crate) struct Constraints {
    kin: Arc<Kinematics>,
    n_t: usize,
    n_c: usize,
    with_continuity: bool,
    max_speed: Option<f64>,
    max_turn: Option<f64>,
    h: Vec<f64>,
    objects: Composite,
    obstacles: Option<Composite>,
    n_obs: usize,
    pub offsets: Offsets,
    /// `g` of the last evaluation.
    pub values: Vec<f64>,
    /// Row partials of the last evaluation.
    pub partials: Vec<Partials>,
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

impl Constraints {
    /// The families of `problem`; `with_continuity` for the full parameterization.
    /// `sdf` sets the signed-distance settings of both composites (exact by default).
    pub fn new(
        problem: &ContactProblem,
        kin: Arc<Kinematics>,
        with_continuity: bool,
        sdf: SdfSettings,
    ) -> Self {
        let n_t = problem.num_intervals();
        let n_c = problem.num_contacts();
        let dofs = problem.effector.dofs;
        let max_speed = problem.effector.max_speed.filter(|_| dofs.x || dofs.y);
        let max_turn = problem.effector.max_turn_rate.filter(|_| dofs.theta);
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
            let mut members = Vec::with_capacity(n_obs * (n_t + 1));
            for j in 0..=n_t {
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
        let rows_c = if with_continuity { 2 * n_c * n_t } else { 0 };
        let rows_p = n_c * (n_t + 1);
        let rows_o = if n_obs > 0 { rows_p } else { 0 };
        let rows_s = if max_speed.is_some() { n_t } else { 0 };
        let rows_t = if max_turn.is_some() { n_t } else { 0 };
        let offsets = Offsets {
            continuity: 0,
            non_penetration: rows_c,
            obstacles: rows_c + rows_p,
            speed: rows_c + rows_p + rows_o,
            turn: rows_c + rows_p + rows_o + rows_s,
            total: rows_c + rows_p + rows_o + rows_s + rows_t,
        };
        Self {
            kin,
            n_t,
            n_c,
            with_continuity,
            max_speed,
            max_turn,
            h: problem.steps.iter().map(|s| s.h).collect(),
            objects: Composite::with_settings(members, sdf),
            obstacles,
            n_obs,
            offsets,
            values: vec![0.0; offsets.total],
            partials: vec![Partials::default(); offsets.total],
        }
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.offsets.total
    }

    /// Row bounds.
    pub fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        let o = self.offsets;
        for r in 0..o.non_penetration {
            lo[r] = 0.0;
            hi[r] = 0.0;
        }
        for r in o.non_penetration..o.speed {
            lo[r] = 0.0;
            hi[r] = f64::INFINITY;
        }
        for k in 1..=self.n_t {
            if let Some(v) = self.max_speed {
                lo[o.speed + k - 1] = f64::NEG_INFINITY;
                hi[o.speed + k - 1] = (self.h[k] * v).powi(2);
            }
            if let Some(w) = self.max_turn {
                lo[o.turn + k - 1] = -self.h[k] * w;
                hi[o.turn + k - 1] = self.h[k] * w;
            }
        }
    }

    /// Calls `f(z)` for every state entry row `r` can depend on anywhere (setup time).
    pub fn structure_z(&self, r: usize, mut f: impl FnMut(usize)) {
        let o = self.offsets;
        let n_c = self.n_c;
        if r < o.non_penetration {
            let k = r / (2 * n_c) + 1;
            let i = (r % (2 * n_c)) / 2;
            for c in 0..3 {
                f(pose_z(k - 1, c));
                f(pose_z(k, c));
            }
            f(s_z(self.n_t, i, k));
        } else if r < o.speed {
            for k in 0..=self.n_t {
                for c in 0..3 {
                    f(pose_z(k, c));
                }
            }
        } else {
            let (k, coords) = if r < o.turn {
                (r - o.speed + 1, 0..2)
            } else {
                (r - o.turn + 1, 2..3)
            };
            for c in coords {
                f(pose_z(k - 1, c));
                f(pose_z(k, c));
            }
        }
    }

    /// Evaluates every row and its partials at `state`.
    pub fn eval(&mut self, state: &State) {
        let o = self.offsets;
        let (n_t, n_c) = (self.n_t, self.n_c);
        let kin = &*self.kin;
        if self.with_continuity {
            for k in 1..=n_t {
                for i in 0..n_c {
                    let ev = continuity(
                        kin,
                        &state.poses[k - 1],
                        &state.poses[k],
                        state.s(i, k),
                        i,
                        k,
                    );
                    for r in 0..2 {
                        let row = o.continuity + 2 * (n_c * (k - 1) + i) + r;
                        self.values[row] = ev.residual[r];
                        let p = &mut self.partials[row];
                        p.clear();
                        p.push_pose(
                            k - 1,
                            [ev.d_prev[(r, 0)], ev.d_prev[(r, 1)], ev.d_prev[(r, 2)]],
                        );
                        p.push_pose(k, [ev.d_cur[(r, 0)], ev.d_cur[(r, 1)], ev.d_cur[(r, 2)]]);
                        p.s = Some((s_z(n_t, i, k), ev.d_s[r]));
                    }
                }
            }
        }
        // Non-penetration: the snapshots Psi^E[j] posed E[j]^{-1} O[j].
        self.objects.set_poses(
            state
                .poses
                .iter()
                .zip(&kin.object_poses)
                .map(|(e, ob)| e.inverse().compose(ob)),
        );
        for k in 0..=n_t {
            let e = &state.poses[k];
            for i in 0..n_c {
                let q = kin.point_e(e, i, k);
                let sdf = self.objects.signed_distance(&q, Some(k));
                let row = o.non_penetration + k * n_c + i;
                self.values[row] = sdf.distance;
                let p = &mut self.partials[row];
                p.clear();
                push_query_point(p, kin, e, i, k, &sdf);
                sdf.for_each_pose_gradient(&self.objects, |m, g| {
                    let ob = kin.object_poses[m];
                    let g_e = member_pose_chain(&state.poses[m], &Point2::new(ob.x, ob.y), &g);
                    p.push_pose(m, g_e);
                });
            }
        }
        if let Some(obs) = self.obstacles.as_mut() {
            let n_obs = self.n_obs;
            obs.set_poses(
                state
                    .poses
                    .iter()
                    .flat_map(|e| std::iter::repeat_n(e.inverse(), n_obs)),
            );
            for k in 0..=n_t {
                let e = &state.poses[k];
                for i in 0..n_c {
                    let q = kin.point_e(e, i, k);
                    let sdf = obs.signed_distance(&q, None);
                    let row = o.obstacles + k * n_c + i;
                    self.values[row] = sdf.distance;
                    let p = &mut self.partials[row];
                    p.clear();
                    push_query_point(p, kin, e, i, k, &sdf);
                    sdf.for_each_pose_gradient(obs, |m, g| {
                        let j = m / n_obs;
                        let g_e = member_pose_chain(&state.poses[j], &Point2::origin(), &g);
                        p.push_pose(j, g_e);
                    });
                }
            }
        }
        for k in 1..=n_t {
            let (a, b) = (&state.poses[k - 1], &state.poses[k]);
            if self.max_speed.is_some() {
                let (dx, dy) = (b.x - a.x, b.y - a.y);
                let row = o.speed + k - 1;
                self.values[row] = dx * dx + dy * dy;
                let p = &mut self.partials[row];
                p.clear();
                p.push_pose(k, [2.0 * dx, 2.0 * dy, 0.0]);
                p.push_pose(k - 1, [-2.0 * dx, -2.0 * dy, 0.0]);
            }
            if self.max_turn.is_some() {
                let row = o.turn + k - 1;
                self.values[row] = b.theta - a.theta;
                let p = &mut self.partials[row];
                p.clear();
                p.push_pose(k, [0.0, 0.0, 1.0]);
                p.push_pose(k - 1, [0.0, 0.0, -1.0]);
            }
        }
    }

    /// The worst violation of each family at the last evaluation (continuity from `state`,
    /// whatever the parameterization).
    pub fn violations(&self, state: &State) -> Violations {
        let o = self.offsets;
        let mut v = Violations::default();
        for k in 1..=self.n_t {
            for i in 0..self.n_c {
                let ev = continuity(
                    &self.kin,
                    &state.poses[k - 1],
                    &state.poses[k],
                    state.s(i, k),
                    i,
                    k,
                );
                v.continuity = v.continuity.max(ev.residual.norm());
            }
        }
        for r in o.non_penetration..o.obstacles {
            v.non_penetration = v.non_penetration.max(-self.values[r]);
        }
        for r in o.obstacles..o.speed {
            v.obstacles = v.obstacles.max(-self.values[r]);
        }
        for k in 1..=self.n_t {
            if let Some(s) = self.max_speed {
                let d = self.values[o.speed + k - 1].sqrt();
                v.rates = v.rates.max(d - self.h[k] * s);
            }
            if let Some(w) = self.max_turn {
                v.rates = v
                    .rates
                    .max(self.values[o.turn + k - 1].abs() - self.h[k] * w);
            }
        }
        v
    }

    /// `phi[k](p_i^E[k])` of the last evaluation.
    #[inline]
    pub fn phi(&self, i: usize, k: usize) -> f64 {
        self.values[self.offsets.non_penetration + k * self.n_c + i]
    }

    /// The partials of `phi[k](p_i^E[k])` of the last evaluation.
    #[inline]
    pub fn phi_partials(&self, i: usize, k: usize) -> &Partials {
        &self.partials[self.offsets.non_penetration + k * self.n_c + i]
    }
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
