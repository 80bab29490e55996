//! Contact points and tangents seen from the effector (thesis Sec. 2.1.1) and their
//! derivatives with respect to the effector pose.
//!
//! The world contact point and tangent of contact `i` at step `k` are precomputed once:
//! `w_i[k] = R(theta_O[k]) p_i^O[k] + p_O[k]` and `delta_i[k] = R(theta_O[k]) d_i^O[k]`.
//! In the effector frame `p_i^E[k] = R(-theta_E[k]) (w_i[k] - p_E[k])` and
//! `d_i^E[k] = R(-theta_E[k]) delta_i[k]`.

use nalgebra::{Matrix2x3, Point2, Vector2};

use crate::contact::layout::State;
use crate::contact::problem::ContactProblem;
use crate::geometry::{perp, Pose};

/// The world-frame contact data of a problem, indexed `[k * n_c + i]`.
#[derive(Debug, Clone)]
pub(crate) struct Kinematics {
    pub n_t: usize,
    pub n_c: usize,
    /// `w_i[k]`, world contact points.
    pub w: Vec<Point2<f64>>,
    /// `delta_i[k]`, unit world contact tangents.
    pub delta: Vec<Vector2<f64>>,
    /// The object poses `O[k]` in the world.
    pub object_poses: Vec<Pose>,
}

impl Kinematics {
    /// Precomputes the world contact data (tangents normalized here as well).
    pub fn new(problem: &ContactProblem) -> Self {
        let n_t = problem.num_intervals();
        let n_c = problem.num_contacts();
        let mut w = Vec::with_capacity((n_t + 1) * n_c);
        let mut delta = Vec::with_capacity((n_t + 1) * n_c);
        for step in &problem.steps {
            for c in &step.contacts {
                w.push(step.pose.transform_point(&c.point_o));
                let d = step.pose.transform_vector(&c.tangent_o);
                delta.push(d / d.norm());
            }
        }
        Self {
            n_t,
            n_c,
            w,
            delta,
            object_poses: problem.steps.iter().map(|s| s.pose).collect(),
        }
    }

    /// `p_i^E[k]` for the effector pose `e` at step `k`.
    #[inline]
    pub(crate) fn point_e(&self, e: &Pose, i: usize, k: usize) -> Point2<f64> {
        e.inverse_transform_point(&self.w[k * self.n_c + i])
    }

    /// `d_i^E[k]` for the effector pose `e` at step `k`.
    #[inline]
    pub(crate) fn tangent_e(&self, e: &Pose, i: usize, k: usize) -> Vector2<f64> {
        e.inverse_transform_vector(&self.delta[k * self.n_c + i])
    }

    /// `d p_i^E[k] / d (x, y, theta)_E[k]`.
    #[inline]
    pub(crate) fn point_e_jacobian(&self, e: &Pose, i: usize, k: usize) -> Matrix2x3<f64> {
        e.inverse_transform_point_jacobian(&self.w[k * self.n_c + i])
    }
}

/// The continuity residual (Eq. (2.1), (2.3b)) of contact `i` between steps `k - 1` and `k`,
/// in the effector frame:
/// `c = p_i^E[k] - p_i^E[k-1] - s/2 (d_i^E[k-1] + d_i^E[k])`,
/// with its derivatives with respect to `E[k-1]`, `E[k]` (each `2 x 3`, columns `x, y, theta`)
/// and `s = s_i[k]`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ContinuityEval {
    pub residual: Vector2<f64>,
    pub d_prev: Matrix2x3<f64>,
    pub d_cur: Matrix2x3<f64>,
    pub d_s: Vector2<f64>,
}

/// Evaluates [`ContinuityEval`]. `d d^E / d theta_E = -perp(d^E)` (a rotation of the frame by
/// `+dtheta` turns every effector-frame vector by `-dtheta`).
#[inline]
pub(crate) fn continuity(
    kin: &Kinematics,
    e_prev: &Pose,
    e_cur: &Pose,
    s: f64,
    i: usize,
    k: usize,
) -> ContinuityEval {
    let p_prev = kin.point_e(e_prev, i, k - 1);
    let p_cur = kin.point_e(e_cur, i, k);
    let d_prev = kin.tangent_e(e_prev, i, k - 1);
    let d_cur = kin.tangent_e(e_cur, i, k);
    let residual = p_cur - p_prev - 0.5 * s * (d_prev + d_cur);
    let mut jp = -kin.point_e_jacobian(e_prev, i, k - 1);
    let mut jc = kin.point_e_jacobian(e_cur, i, k);
    let turn_prev = -perp(&d_prev);
    let turn_cur = -perp(&d_cur);
    for r in 0..2 {
        jp[(r, 2)] -= 0.5 * s * turn_prev[r];
        jc[(r, 2)] -= 0.5 * s * turn_cur[r];
    }
    ContinuityEval {
        residual,
        d_prev: jp,
        d_cur: jc,
        d_s: -0.5 * (d_prev + d_cur),
    }
}

/// The second derivatives of the continuity residual [`continuity`] (both components) over
/// `(x, y, theta)_E[k-1], (x, y, theta)_E[k], s` (7 x 7, symmetric). With
/// `p = R(-theta)(w - t)` and `d = R(-theta) delta`: `d^2 p / d theta^2 = -p`,
/// `d^2 p / d theta d t_c = perp(R(-theta) e_c)`, `d^2 d / d theta^2 = -d`; the residual is
/// `p_k - p_{k-1} - s/2 (d_{k-1} + d_k)`.
pub(crate) fn continuity_hessian(
    kin: &Kinematics,
    e_prev: &Pose,
    e_cur: &Pose,
    s: f64,
    i: usize,
    k: usize,
) -> [[Vector2<f64>; 7]; 7] {
    let mut h = [[Vector2::zeros(); 7]; 7];
    let p_prev = kin.point_e(e_prev, i, k - 1).coords;
    let p_cur = kin.point_e(e_cur, i, k).coords;
    let d_prev = kin.tangent_e(e_prev, i, k - 1);
    let d_cur = kin.tangent_e(e_cur, i, k);
    h[2][2] = p_prev + 0.5 * s * d_prev;
    h[5][5] = -p_cur + 0.5 * s * d_cur;
    let r_prev = crate::geometry::rotation(-e_prev.theta);
    let r_cur = crate::geometry::rotation(-e_cur.theta);
    for c in 0..2 {
        let a = -perp(&r_prev.column(c).into_owned());
        h[2][c] = a;
        h[c][2] = a;
        let b = perp(&r_cur.column(c).into_owned());
        h[5][3 + c] = b;
        h[3 + c][5] = b;
    }
    let sp = 0.5 * perp(&d_prev);
    let sc = 0.5 * perp(&d_cur);
    h[6][2] = sp;
    h[2][6] = sp;
    h[6][5] = sc;
    h[5][6] = sc;
    h
}

/// The continuity rows `(k, i, r)` to keep: per step, a linearly independent subset of the
/// `2 N_c` rows' derivatives with respect to that step's own unknowns (the allowed DOFs of
/// `E[k]` and `s_i[k]`), chosen greedily in row order by Gram-Schmidt at `state`. The kept rows
/// of all steps are then independent (the Jacobian is block lower-bidiagonal), so Ipopt is
/// never given more equalities than it can satisfy; a dropped row is redundant at `state` and
/// checked on every reported point.
pub(crate) fn independent_continuity_rows(
    kin: &Kinematics,
    dofs: &[usize],
    state: &State,
) -> Vec<(usize, usize, usize)> {
    let n_c = kin.n_c;
    let n_u = dofs.len() + n_c;
    let mut kept = Vec::with_capacity(2 * n_c * kin.n_t);
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(n_u);
    let mut v = vec![0.0; n_u];
    for k in 1..=kin.n_t {
        basis.clear();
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
                v.fill(0.0);
                for (t, &c) in dofs.iter().enumerate() {
                    v[t] = ev.d_cur[(r, c)];
                }
                v[dofs.len() + i] = ev.d_s[r];
                let norm0 = v.iter().map(|a| a * a).sum::<f64>().sqrt();
                for b in &basis {
                    let d: f64 = v.iter().zip(b).map(|(a, b)| a * b).sum();
                    for (a, bb) in v.iter_mut().zip(b) {
                        *a -= d * bb;
                    }
                }
                let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
                if norm > 1e-9 * norm0.max(1e-300) && basis.len() < n_u {
                    basis.push(v.iter().map(|a| a / norm).collect());
                    kept.push((k, i, r));
                }
            }
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::samples;

    #[test]
    fn continuity_hessian_matches_differences() {
        let problem = samples::pickup(4);
        let kin = Kinematics::new(&problem);
        let base = [0.1, -0.4, 0.3, 0.15, -0.35, 0.2, 0.07];
        let eval = |v: &[f64; 7]| {
            continuity(
                &kin,
                &Pose::new(v[0], v[1], v[2]),
                &Pose::new(v[3], v[4], v[5]),
                v[6],
                0,
                2,
            )
        };
        let grad = |v: &[f64; 7]| {
            let e = eval(v);
            let mut g = [Vector2::zeros(); 7];
            for c in 0..3 {
                g[c] = e.d_prev.column(c).into_owned();
                g[3 + c] = e.d_cur.column(c).into_owned();
            }
            g[6] = e.d_s;
            g
        };
        let h = continuity_hessian(
            &kin,
            &Pose::new(base[0], base[1], base[2]),
            &Pose::new(base[3], base[4], base[5]),
            base[6],
            0,
            2,
        );
        let step = 1e-6;
        for a in 0..7 {
            let mut p = base;
            let mut m = base;
            p[a] += step;
            m[a] -= step;
            let (gp, gm) = (grad(&p), grad(&m));
            for b in 0..7 {
                let fd = (gp[b] - gm[b]) / (2.0 * step);
                assert!(
                    (fd - h[b][a]).norm() < 1e-6,
                    "({b}, {a}): {fd} vs {}",
                    h[b][a]
                );
            }
        }
    }
}
