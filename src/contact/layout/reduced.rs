//! The reduced parameterization of Sec. 2.4: `N_p = N_d - N_c` free variables per step, the
//! other `2 N_c` unknowns of the step solved from continuity (Eq. (2.1)).
//!
//! At step `k >= 1` the unknowns are `u = (allowed pose DOFs of E[k], s_0[k] .. s_{N_c-1}[k])`
//! (`N_d + N_c` of them) and continuity gives `2 N_c` equations `F(E[k-1], u) = 0`. Given
//! `E[k-1]` and the free entries of `u`, the dependent entries are found by Newton's method
//! (with a backtracking line search on `max |F|`), started from `E[k-1]` and `s_i[k-1]` (0 at
//! `k = 1`) so that the map `x -> z` is a function of `x` alone. When theta is free, `F` is
//! affine in the dependents and Newton ends after one step; when a path length is free, theta
//! is dependent and the solve is truly nonlinear.
//!
//! Derivatives come from the implicit function theorem: with `A = dF/du_dep`,
//! `du_dep/dx = -A^{-1} (dF/du_free du_free/dx + dF/dE[k-1] dE[k-1]/dx)`, propagated step to
//! step, so `E[k]` depends on the free variables of all steps `<= k` (dense lower-triangular).
//!
//! Choosing the free variables (Sec. 2.5.5): at each step the candidates are tried in order of
//! preference (default: theta, then `s_0, s_1, ..`, then `x, y`); a choice is *degenerate* when
//! the column-scaled `A` has `sigma_min / sigma_max` below [`ReducedOptions::degenerate_tol`] at
//! the initial guess — for example when the contact tangents are parallel at steps `k - 1` and
//! `k`, theta cannot be set freely (it must keep the object's orientation in the effector
//! frame) and a path length becomes the free variable for that step. The choice is made once,
//! at construction, and kept for the whole solve.

use std::sync::Arc;

use nalgebra::DMatrix;

use super::linalg::lu_solve;
use super::step::{newton, Scratch, StepModel};
use super::{coord, num_state, pose_z, s_z, set_coord, LayoutError, State};
use crate::contact::kinematics::Kinematics;
use crate::geometry::Pose;

/// A variable that can be free at a step of the reduced parameterization.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FreeVariable {
    /// Pose coordinate `c` (0 = x, 1 = y, 2 = theta) of `E[k]`.
    Pose(usize),
    /// The path length `s_i[k]` of contact `i`.
    PathLength(usize),
}

/// Settings of the reduced parameterization.
#[derive(Debug, Clone, PartialEq)]
pub struct ReducedOptions {
    /// Free-variable candidates in order of preference; `None` (the default) means theta, then
    /// `s_0 .. s_{N_c-1}`, then `x`, `y` (only allowed DOFs count). Unlisted unknowns are
    /// appended in that default order, so a valid choice always exists.
    pub preference: Option<Vec<FreeVariable>>,
    /// A choice of free variables is degenerate at a step when the column-scaled continuity
    /// Jacobian of the dependents has `sigma_min / sigma_max` below this. Default `1e-6`.
    pub degenerate_tol: f64,
    /// Newton's stopping tolerance on `max |F|`, relative to `1 + max_i |p_i^E[k-1]|`.
    /// Default `1e-13`.
    pub newton_tol: f64,
    /// Newton iterations per step. Default 50.
    pub max_newton: usize,
}

impl Default for ReducedOptions {
    fn default() -> Self {
        Self {
            preference: None,
            degenerate_tol: 1e-6,
            newton_tol: 1e-13,
            max_newton: 50,
        }
    }
}

/// The reduced parameterization (see the module docs).
///
/// Variables: the allowed DOFs of `E[0]` when the start is free, then, for `k = 1..=N_t`, the
/// `N_p` free values of step `k`.
#[derive(Debug, Clone)]
pub struct ReducedLayout {
    model: StepModel,
    opts: ReducedOptions,
    n_t: usize,
    n_p: usize,
    x0: usize,
    nx: usize,
    free: Vec<usize>,
    dep: Vec<usize>,
    state: State,
    dzdx: Vec<f64>,
    sc: Scratch,
}

impl ReducedLayout {
    /// Builds the layout, choosing the free variables of every step at the initial guess
    /// `guess` (`N_t + 1` poses), and returns it with the initial variables.
    ///
    /// # Errors
    /// [`LayoutError::OverDetermined`] when `N_d < N_c`, [`LayoutError::Propagation`] when no choice of free
    /// variables lets continuity be solved at some step.
    pub(crate) fn new(
        kin: Arc<Kinematics>,
        dofs: &[usize],
        start: Pose,
        fix_start: bool,
        guess: &[Pose],
        opts: &ReducedOptions,
    ) -> Result<(Self, Vec<f64>), LayoutError> {
        let n_t = kin.n_t;
        let n_c = kin.n_c;
        let n_d = dofs.len();
        if n_d < n_c {
            return Err(LayoutError::OverDetermined { n_d, n_c });
        }
        // N_p = 0 with a fixed start is allowed here (the motion is then fully determined by
        // continuity: used to make an initial guess continuity-feasible); the NLP refuses it.
        let n_p = n_d - n_c;
        let x0 = if fix_start { 0 } else { n_d };
        let nx = x0 + n_t * n_p;
        let model = StepModel {
            kin,
            dofs: dofs.to_vec(),
            start,
            n_c,
        };
        let n_u = model.n_u();
        let n_dep = 2 * n_c;
        let sc = Scratch {
            u: vec![0.0; n_u],
            u_trial: vec![0.0; n_u],
            f: vec![0.0; n_dep],
            f_trial: vec![0.0; n_dep],
            ju: vec![0.0; n_dep * n_u],
            jp: vec![0.0; n_dep * 3],
            a: vec![0.0; n_dep * n_dep],
            piv: vec![0; n_dep],
            tmp: vec![0.0; n_dep],
            rhs: vec![0.0; n_dep * nx.max(1)],
        };
        let mut poses = vec![start; n_t + 1];
        let mut x = Vec::with_capacity(nx);
        if !fix_start {
            for &c in dofs {
                set_coord(&mut poses[0], c, coord(&guess[0], c));
                x.push(coord(&guess[0], c));
            }
        }
        let mut layout = Self {
            model,
            opts: opts.clone(),
            n_t,
            n_p,
            x0,
            nx,
            free: Vec::with_capacity(n_t * n_p),
            dep: Vec::with_capacity(n_t * n_dep),
            state: State::new(poses, n_c),
            dzdx: vec![0.0; num_state(n_t, n_c) * nx],
            sc,
        };
        let order = layout.preference_order();
        let combos = combinations(&order, n_p);
        for (k, g) in guess.iter().enumerate().take(n_t + 1).skip(1) {
            let chosen = layout.choose_step(k, g, &combos)?;
            let (free, dep) = chosen;
            for &f in &free {
                x.push(layout.sc.u[f]);
            }
            layout.free.extend_from_slice(&free);
            layout.dep.extend_from_slice(&dep);
            layout.store_step(k);
        }
        layout.set_x(&x)?;
        Ok((layout, x))
    }

    /// Unknown indices in order of preference.
    fn preference_order(&self) -> Vec<usize> {
        let n_d = self.model.n_d();
        let dofs = &self.model.dofs;
        let to_u = |v: &FreeVariable| match *v {
            FreeVariable::Pose(c) => dofs.iter().position(|&d| d == c),
            FreeVariable::PathLength(i) => (i < self.model.n_c).then_some(n_d + i),
        };
        let mut default = Vec::new();
        default.extend(dofs.iter().position(|&d| d == 2));
        default.extend((0..self.model.n_c).map(|i| n_d + i));
        default.extend(
            dofs.iter()
                .enumerate()
                .filter(|(_, &d)| d != 2)
                .map(|(t, _)| t),
        );
        let mut order: Vec<usize> = Vec::new();
        if let Some(pref) = &self.opts.preference {
            for v in pref {
                if let Some(u) = to_u(v) {
                    if !order.contains(&u) {
                        order.push(u);
                    }
                }
            }
        }
        for u in default {
            if !order.contains(&u) {
                order.push(u);
            }
        }
        order
    }

    /// Picks the free variables of step `k` and solves the step from the guess.
    fn choose_step(
        &mut self,
        k: usize,
        guess: &Pose,
        combos: &[Vec<usize>],
    ) -> Result<(Vec<usize>, Vec<usize>), LayoutError> {
        let n_d = self.model.n_d();
        let n_u = self.model.n_u();
        let e_prev = self.state.poses[k - 1];
        // The guess for u: the guess pose's DOFs and least-squares path lengths.
        let mut u_guess = vec![0.0; n_u];
        for (t, &c) in self.model.dofs.iter().enumerate() {
            u_guess[t] = coord(guess, c);
        }
        let g_pose = self.model.pose_of(&u_guess);
        for i in 0..self.model.n_c {
            let kin = &self.model.kin;
            let dp = kin.point_e(&g_pose, i, k) - kin.point_e(&e_prev, i, k - 1);
            let m = 0.5 * (kin.tangent_e(&e_prev, i, k - 1) + kin.tangent_e(&g_pose, i, k));
            u_guess[n_d + i] = if m.norm_squared() > 1e-12 {
                dp.dot(&m) / m.norm_squared()
            } else {
                0.0
            };
        }
        let n_dep = 2 * self.model.n_c;
        let mut f = vec![0.0; n_dep];
        let mut ju = vec![0.0; n_dep * n_u];
        let mut jp = vec![0.0; n_dep * 3];
        self.model
            .residual(k, &e_prev, &u_guess, &mut f, Some((&mut ju, &mut jp)));
        let mut ranked: Vec<(bool, f64, usize)> = Vec::new();
        for (ci, free) in combos.iter().enumerate() {
            let dep: Vec<usize> = (0..n_u).filter(|u| !free.contains(u)).collect();
            let mut a = DMatrix::<f64>::zeros(n_dep, n_dep);
            for (q, &d) in dep.iter().enumerate() {
                let norm = (0..n_dep)
                    .map(|r| ju[r * n_u + d].powi(2))
                    .sum::<f64>()
                    .sqrt();
                for r in 0..n_dep {
                    a[(r, q)] = if norm > 0.0 {
                        ju[r * n_u + d] / norm
                    } else {
                        0.0
                    };
                }
            }
            let sv = a.singular_values();
            let (lo, hi) = sv
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(l, h), &s| (l.min(s), h.max(s)));
            let ratio = if hi > 0.0 { lo / hi } else { 0.0 };
            ranked.push((ratio >= self.opts.degenerate_tol, ratio, ci));
        }
        // Acceptable choices in preference order first, then the rest, best conditioned first.
        ranked.sort_by(|a, b| {
            b.0.cmp(&a.0).then(if a.0 {
                a.2.cmp(&b.2)
            } else {
                b.1.partial_cmp(&a.1).unwrap_or(std::cmp::Ordering::Equal)
            })
        });
        let mut last_err = String::from("no candidate free variables");
        for &(_, _, ci) in &ranked {
            let free = combos[ci].clone();
            let dep: Vec<usize> = (0..n_u).filter(|u| !free.contains(u)).collect();
            self.start_u(k);
            for &fi in &free {
                self.sc.u[fi] = u_guess[fi];
            }
            match newton(&self.model, k, &e_prev, &dep, &self.opts, &mut self.sc) {
                Ok(()) => return Ok((free, dep)),
                Err(e) => last_err = e,
            }
        }
        Err(LayoutError::Propagation {
            step: k,
            reason: last_err,
        })
    }

    /// Newton's start at step `k`: `E[k-1]`'s DOFs and `s_i[k-1]` (0 at `k = 1`).
    fn start_u(&mut self, k: usize) {
        let n_d = self.model.n_d();
        let e_prev = self.state.poses[k - 1];
        for (t, &c) in self.model.dofs.iter().enumerate() {
            self.sc.u[t] = coord(&e_prev, c);
        }
        for i in 0..self.model.n_c {
            self.sc.u[n_d + i] = if k > 1 { self.state.s(i, k - 1) } else { 0.0 };
        }
    }

    /// Copies the solved `u` of step `k` into the state.
    fn store_step(&mut self, k: usize) {
        let n_d = self.model.n_d();
        self.state.poses[k] = self.model.pose_of(&self.sc.u);
        for i in 0..self.model.n_c {
            self.state.set_s(i, k, self.sc.u[n_d + i]);
        }
    }

    /// The number of variables.
    pub fn num_variables(&self) -> usize {
        self.nx
    }

    /// The free variables chosen for step `k >= 1`.
    pub fn free_variables(&self, k: usize) -> Vec<FreeVariable> {
        let n_d = self.model.n_d();
        self.free[(k - 1) * self.n_p..k * self.n_p]
            .iter()
            .map(|&u| {
                if u < n_d {
                    FreeVariable::Pose(self.model.dofs[u])
                } else {
                    FreeVariable::PathLength(u - n_d)
                }
            })
            .collect()
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// How many leading variables state entry `z` can depend on.
    pub(crate) fn prefix_of(&self, z: usize) -> usize {
        let n_pose = 3 * (self.n_t + 1);
        if z < n_pose {
            let (k, c) = (z / 3, z % 3);
            if !self.model.dofs.contains(&c) {
                0
            } else {
                self.x0 + k * self.n_p
            }
        } else {
            let k = (z - n_pose) % self.n_t + 1;
            self.x0 + k * self.n_p
        }
    }

    /// `row[..] += coeff * dz/dx`.
    #[inline]
    pub(crate) fn add_z(&self, z: usize, coeff: f64, row: &mut [f64]) {
        let p = self.prefix_of(z);
        let t = &self.dzdx[z * self.nx..z * self.nx + p];
        for (r, &d) in row[..p].iter_mut().zip(t) {
            *r += coeff * d;
        }
    }

    /// Propagates `x` through every step, updating the state and `dz/dx`.
    ///
    /// # Errors
    /// [`LayoutError::Propagation`] when a step's Newton solve fails.
    pub fn set_x(&mut self, x: &[f64]) -> Result<(), LayoutError> {
        let nx = self.nx;
        let n_d = self.model.n_d();
        let n_u = self.model.n_u();
        let n_dep = 2 * self.model.n_c;
        let n_t = self.n_t;
        if self.x0 > 0 {
            let mut e0 = self.model.start;
            for (t, &c) in self.model.dofs.iter().enumerate() {
                set_coord(&mut e0, c, x[t]);
                let z = pose_z(0, c);
                self.dzdx[z * nx + t] = 1.0;
            }
            self.state.poses[0] = e0;
        }
        for k in 1..=n_t {
            let e_prev = self.state.poses[k - 1];
            self.start_u(k);
            let off = self.x0 + (k - 1) * self.n_p;
            for t in 0..self.n_p {
                let fi = self.free[(k - 1) * self.n_p + t];
                self.sc.u[fi] = x[off + t];
            }
            let dep = &self.dep[(k - 1) * n_dep..k * n_dep];
            newton(&self.model, k, &e_prev, dep, &self.opts, &mut self.sc)
                .map_err(|reason| LayoutError::Propagation { step: k, reason })?;
            self.state.poses[k] = self.model.pose_of(&self.sc.u);
            for i in 0..self.model.n_c {
                self.state.set_s(i, k, self.sc.u[n_d + i]);
            }
            // Implicit function theorem: rhs = dF/du_free du_free/dx + dF/dE[k-1] dE[k-1]/dx.
            let p_prev = off;
            let p_k = off + self.n_p;
            let sc = &mut self.sc;
            let rhs = &mut sc.rhs[..n_dep * p_k];
            rhs.fill(0.0);
            for r in 0..n_dep {
                let row = &mut rhs[r * p_k..(r + 1) * p_k];
                for t in 0..self.n_p {
                    let fi = self.free[(k - 1) * self.n_p + t];
                    row[off + t] += sc.ju[r * n_u + fi];
                }
                for &c in &self.model.dofs {
                    let g = sc.jp[r * 3 + c];
                    let z = pose_z(k - 1, c);
                    let t_prev = &self.dzdx[z * nx..z * nx + p_prev];
                    for (v, &d) in row[..p_prev].iter_mut().zip(t_prev) {
                        *v += g * d;
                    }
                }
            }
            lu_solve(&sc.a, n_dep, &sc.piv, rhs, p_k, &mut sc.tmp);
            let z_of = |u: usize| {
                if u < n_d {
                    pose_z(k, self.model.dofs[u])
                } else {
                    s_z(n_t, u - n_d, k)
                }
            };
            for (q, &d) in dep.iter().enumerate() {
                let z = z_of(d);
                for col in 0..p_k {
                    self.dzdx[z * nx + col] = -rhs[q * p_k + col];
                }
            }
            for t in 0..self.n_p {
                let z = z_of(self.free[(k - 1) * self.n_p + t]);
                let row = &mut self.dzdx[z * nx..z * nx + p_k];
                row.fill(0.0);
                row[off + t] = 1.0;
            }
        }
        Ok(())
    }
}

/// All `r`-subsets of `order`, in lexicographic order of positions (preferred first).
fn combinations(order: &[usize], r: usize) -> Vec<Vec<usize>> {
    fn rec(
        order: &[usize],
        r: usize,
        start: usize,
        cur: &mut Vec<usize>,
        out: &mut Vec<Vec<usize>>,
    ) {
        if cur.len() == r {
            out.push(cur.clone());
            return;
        }
        for i in start..order.len() {
            cur.push(order[i]);
            rec(order, r, i + 1, cur, out);
            cur.pop();
        }
    }
    let mut out = Vec::new();
    rec(order, r, 0, &mut Vec::new(), &mut out);
    out
}
