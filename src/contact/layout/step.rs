//! One step of the reduced parameterization: the continuity system `F(E[k-1], u) = 0` of
//! step `k` (Eq. (2.1) for every contact) and its Newton solve with a backtracking line search.

use std::sync::Arc;

use super::linalg::{lu_factor, lu_solve};
use super::reduced::ReducedOptions;
use super::set_coord;
use crate::contact::kinematics::{continuity, Kinematics};
use crate::geometry::Pose;

/// The immutable model of one step's continuity system.
#[derive(Debug, Clone)]
pub(super) struct StepModel {
    pub kin: Arc<Kinematics>,
    pub dofs: Vec<usize>,
    pub start: Pose,
    pub n_c: usize,
}

impl StepModel {
    pub fn n_d(&self) -> usize {
        self.dofs.len()
    }

    pub fn n_u(&self) -> usize {
        self.dofs.len() + self.n_c
    }

    pub(crate) fn pose_of(&self, u: &[f64]) -> Pose {
        let mut e = self.start;
        for (t, &c) in self.dofs.iter().enumerate() {
            set_coord(&mut e, c, u[t]);
        }
        e
    }

    /// `F(E[k-1], u)` into `f`; with `jac`, also `dF/du` (row-major `2 N_c x n_u`) and
    /// `dF/dE[k-1]` (row-major `2 N_c x 3`).
    pub fn residual(
        &self,
        k: usize,
        e_prev: &Pose,
        u: &[f64],
        f: &mut [f64],
        jac: Option<(&mut [f64], &mut [f64])>,
    ) {
        let e = self.pose_of(u);
        let n_d = self.n_d();
        let n_u = self.n_u();
        let mut jac = jac;
        if let Some((ju, _)) = jac.as_mut() {
            ju.fill(0.0);
        }
        for i in 0..self.n_c {
            let ev = continuity(&self.kin, e_prev, &e, u[n_d + i], i, k);
            for r in 0..2 {
                let row = 2 * i + r;
                f[row] = ev.residual[r];
                if let Some((ju, jp)) = jac.as_mut() {
                    for (t, &c) in self.dofs.iter().enumerate() {
                        ju[row * n_u + t] = ev.d_cur[(r, c)];
                    }
                    ju[row * n_u + n_d + i] = ev.d_s[r];
                    for c in 0..3 {
                        jp[row * 3 + c] = ev.d_prev[(r, c)];
                    }
                }
            }
        }
    }
}

/// Scratch buffers of the per-step solves (allocated once).
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    pub u: Vec<f64>,
    pub u_trial: Vec<f64>,
    pub f: Vec<f64>,
    pub f_trial: Vec<f64>,
    pub ju: Vec<f64>,
    pub jp: Vec<f64>,
    pub a: Vec<f64>,
    pub piv: Vec<usize>,
    pub tmp: Vec<f64>,
    pub rhs: Vec<f64>,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// Newton's method on the dependents `dep` of `u` (free entries held); leaves `ju`, `jp` and
/// the LU factors of `A` (in `a`, `piv`) at the solution.
pub(super) fn newton(
    model: &StepModel,
    k: usize,
    e_prev: &Pose,
    dep: &[usize],
    opts: &ReducedOptions,
    sc: &mut Scratch,
) -> Result<(), String> {
    let n_u = model.n_u();
    let n = dep.len();
    let mut scale = 1.0f64;
    for i in 0..model.n_c {
        scale = scale.max(1.0 + model.kin.point_e(e_prev, i, k - 1).coords.norm());
    }
    let tol = opts.newton_tol * scale;
    for _ in 0..opts.max_newton {
        model.residual(k, e_prev, &sc.u, &mut sc.f, Some((&mut sc.ju, &mut sc.jp)));
        let norm = max_abs(&sc.f);
        if !norm.is_finite() {
            return Err("non-finite continuity residual".into());
        }
        for (r, row) in sc.a.chunks_mut(n).enumerate() {
            for (q, &d) in dep.iter().enumerate() {
                row[q] = sc.ju[r * n_u + d];
            }
        }
        let ratio = lu_factor(&mut sc.a, n, &mut sc.piv);
        if norm <= tol {
            if ratio <= 1e-15 {
                return Err("the dependent unknowns are not determined (singular Jacobian)".into());
            }
            return Ok(());
        }
        if ratio <= 1e-15 {
            return Err("singular continuity Jacobian".into());
        }
        for r in 0..n {
            sc.rhs[r] = -sc.f[r];
        }
        lu_solve(&sc.a, n, &sc.piv, &mut sc.rhs[..n], 1, &mut sc.tmp);
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            sc.u_trial.copy_from_slice(&sc.u);
            for (q, &d) in dep.iter().enumerate() {
                sc.u_trial[d] += alpha * sc.rhs[q];
            }
            model.residual(k, e_prev, &sc.u_trial, &mut sc.f_trial, None);
            let trial = max_abs(&sc.f_trial);
            if trial < norm || trial <= tol {
                accepted = true;
                break;
            }
            alpha *= 0.5;
        }
        if !accepted {
            return Err("Newton's line search failed".into());
        }
        std::mem::swap(&mut sc.u, &mut sc.u_trial);
    }
    Err(format!(
        "Newton did not converge in {} iterations",
        opts.max_newton
    ))
}
