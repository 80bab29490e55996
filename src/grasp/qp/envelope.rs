//! The gradient of the optimal value `J_G*(theta, t)` by the envelope theorem.
//!
//! clarabel solves `min 1/2 x'Px + q'x  s.t.  Ax + s = b, s in K` and returns `(x*, z*)` with
//! `Px* + q + A'z* = 0` (its dual residual). The Lagrangian is
//! `Lag(x, z; p) = 1/2 x'Px + q'x + z'(A(p) x - b)`, and at a solution whose primal and dual
//! parts are unique the optimal value `S*(p)` is differentiable with
//! `dS*/dp = dLag/dp (x*, z*) = z*' (dA/dp) x*` (`P`, `q`, `b` do not depend on `p`).
//!
//! Here `S* = r'r + q'q` (clarabel's objective with `P = 2I` on the displacements) and the
//! metric (3.2) is `J_G* = S* / L^2`, so
//! `dJ_G*/dp = (dS*/dp) / L^2 - 2 J_G* (dL/dp) / L`.
//!
//! Only these entries of `A` depend on the parameters (see `layout`):
//! - `theta`, through `a = [cos theta, sin theta]`, `da/dtheta = a_perp = [-sin theta, cos theta]`:
//!   `-s_j (n_i.a)` in column `q_j` of compliance row `i`, and `n_i.a`, `t_i.a` in the preload row;
//! - `t_i`, through `p_i = v_e + t_i (v_{e+1} - v_e)`, `dp_i/dt_i = e_i`: `p_i x n_i` in column
//!   `r2` of compliance row `i` and in column `c_in` of the torque row, `p_i x t_i` in column
//!   `c_it` of the torque row (constant, since `t_i` is parallel to `e_i`, but kept general).
//!
//! `dL/dt_i = (p_i . e_i) / (N |p_i|)`; undefined at `p_i = 0` (a contact at the object's
//! reference point), where this module uses 0 (the mean of the two one-sided derivatives when
//! the origin lies inside the edge).

use super::layout::{col_cn, col_ct, COL_Q0, COL_R0};
use super::ContactGeometry;

/// Everything the envelope formula needs at an optimum.
pub(super) struct EnvelopeInput<'a> {
    pub contacts: &'a [ContactGeometry],
    pub x: &'a [f64],
    pub z: &'a [f64],
    pub preload_row: Option<usize>,
    pub a: [f64; 2],
    pub p: &'a [[f64; 2]],
    pub length: f64,
    pub metric: f64,
}

fn cross(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[1] - u[1] * v[0]
}

fn dot(u: [f64; 2], v: [f64; 2]) -> f64 {
    u[0] * v[0] + u[1] * v[1]
}

/// Writes `[dJ_G*/dtheta, dJ_G*/dt_0, ..., dJ_G*/dt_{N-1}]` into `grad`.
pub(super) fn metric_gradient(inp: &EnvelopeInput<'_>, grad: &mut [f64]) {
    let n = inp.contacts.len();
    let x = inp.x;
    let z = inp.z;
    let a_perp = [-inp.a[1], inp.a[0]];
    let torque_multiplier = z[2];
    let preload_multiplier = inp.preload_row.map_or(0.0, |row| z[row]);
    let l2 = inp.length * inp.length;
    let r2 = x[COL_R0 + 2];

    let mut ds_dtheta = 0.0;
    for (i, c) in inp.contacts.iter().enumerate() {
        let compliance_multiplier = z[3 + i];
        let normal = [c.normal.x, c.normal.y];
        let tangent = [c.tangent.x, c.tangent.y];
        let edge = [c.edge.x, c.edge.y];
        let c_n = x[col_cn(i)];
        let c_t = x[col_ct(i)];

        // theta: compliance row i, column q_j, entry -s_j (n_i . a).
        let q_j = x[COL_Q0 + c.jaw];
        ds_dtheta += compliance_multiplier * (-c.closing_sign * dot(normal, a_perp)) * q_j;
        // theta: preload row (3.1e), entries n_i . a and t_i . a for contacts on jaw 0.
        if c.jaw == 0 {
            ds_dtheta +=
                preload_multiplier * (dot(normal, a_perp) * c_n + dot(tangent, a_perp) * c_t);
        }

        // t_i: torque row of (3.1b) and column r2 of compliance row i.
        let e_cross_n = cross(edge, normal);
        let e_cross_t = cross(edge, tangent);
        let ds_dt = torque_multiplier * (e_cross_n * c_n + e_cross_t * c_t)
            + compliance_multiplier * e_cross_n * r2;
        let p_norm = dot(inp.p[i], inp.p[i]).sqrt();
        let dl_dt = if p_norm > 0.0 {
            dot(inp.p[i], edge) / (n as f64 * p_norm)
        } else {
            0.0
        };
        grad[1 + i] = ds_dt / l2 - 2.0 * inp.metric * dl_dt / inp.length;
    }
    // L does not depend on theta.
    grad[0] = ds_dtheta / l2;
}
