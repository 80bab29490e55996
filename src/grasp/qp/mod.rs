//! The grasp stability QP, Problem (3.1), its torque-robust variant Problem (3.5), the grasp
//! metric (3.2) and its gradient by the envelope theorem (thesis Sec. 3.2, 3.4, 3.5.2).
//!
//! # The model
//!
//! All quantities are in the object frame O. Contact `i` lies on edge `e` (vertices `v_e`,
//! `v_{e+1}` as written in the file) at `p_i = (1 - t_i) v_e + t_i v_{e+1}`, edge vector
//! `e_i = v_{e+1} - v_e`; `n_i` is the edge's unit normal pointing into the object and
//! `t_i = [-n_iy, n_ix]` (`n_i` turned +90 degrees). The effector x axis is
//! `a = [cos theta, sin theta]`; jaw `j` closes along `a_j = s_j a` with `s_0 = +1`, `s_1 = -1`.
//! `2D cross: u x v = u_x v_y - u_y v_x`.
//!
//! Variables: the object displacement `r = [dx, dy, dtheta]`, the jaw displacements
//! `q = [q0, q1]` along their closing directions, and the contact forces
//! `c = [c_0n, c_0t, ..., c_{N-1}n, c_{N-1}t]`, the force *on the object* at each contact in the
//! `(n_i, t_i)` basis.
//!
//! Grasp matrix `G` (3 x 2N), the wrench on the object of unit contact forces:
//! column `(i, n)` = `[n_i; p_i x n_i]`, column `(i, t)` = `[t_i; p_i x t_i]`.
//!
//! Hand matrix `J` (2N x 2), the contact-frame displacement of the jaw surface per unit jaw
//! displacement: row `(i, n)` = `(n_i . a_j) e_j'`, row `(i, t)` = `(t_i . a_j) e_j'`, where
//! `j` is contact `i`'s jaw and `e_j` the j-th unit vector of R^2.
//!
//! Then `G'r` is the displacement of the object's material point at `p_i` along `n_i` and
//! `t_i` (small rotation: `[dx, dy] + dtheta [-p_y, p_x]`), and the virtual spring deformation
//! `d = G'r - Jq` (thesis Sec. 3.2.1) is object motion minus jaw motion: `d_in < 0` when the
//! jaw pushes into the object, i.e. the spring is compressed.
//!
//! Problem (3.1), with the thesis's compliance model (Haas-Heger; unit spring constant):
//! ```text
//! min_{r,q,c}  (r'r + q'q) / L^2                                        (3.1a), (3.2)
//! s.t.  G c + w = 0                                                     (3.1b)
//!       c_in = -d_in = -(n_i.[dx,dy] + (p_i x n_i) dtheta - s_j (n_i.a) q_j)   (3.1c)
//!       d_in <= 0                                                       (3.1d)
//!       [1, 0] J'c = sum_{i in M_0} (n_i.a) c_in + (t_i.a) c_it = F     (3.1e)
//!       -mu c_in <= c_it <= mu c_in                                     (3.1f)
//! ```
//! Only the normal springs exist: the tangential deformations `d_it` are defined by the same
//! relation but constrain nothing (the thesis: "tangent forces are not affected by the virtual
//! springs, but are constrained to lie within their friction cones"; the matrix B of Sec. 3.2.2
//! holds only every other row of `[G', -J]`). The tangential forces `c_it` are therefore free
//! variables, limited only by (3.1b), (3.1e) and (3.1f).
//!
//! `L = (1/N) sum_i |p_i|`, the mean distance of the contacts from the object's origin.
//!
//! Problem (3.5) is the same with `F` a free variable: (3.5e) then only defines `F`, so it is
//! dropped from the QP (and the resulting `F` is reported in [`QpSolution::preload`]).
//!
//! # How it is solved
//!
//! clarabel's standard form `min 1/2 x'Px s.t. Ax + s = b, s in K` with
//! `x = [r, q, c]`, `P = 2 I` on `[r, q]` (so clarabel's objective is `S = r'r + q'q` and
//! `J_G* = S*/L^2`), equality rows (zero cone) for (3.1b), (3.1c), (3.1e), and non-negative rows
//! for (3.1f). For `mu > 0`, (3.1d) is implied by (3.1f) (adding its two sides gives
//! `2 mu c_in >= 0`, and `c_in = -d_in`), so it is left out: a redundant active row would make
//! the multipliers non-unique and the envelope gradient ill-defined. For `mu = 0`, (3.1f) is
//! written as `c_it = 0` (equality rows: two opposite inequalities would leave no interior for
//! the interior-point method) and (3.1d) as `c_in >= 0`.
//!
//! The sparsity of `A` does not depend on `theta` or `t`; [`GraspQp`] builds the clarabel
//! solver once per object and only overwrites values of `A` on each solve (no new structure, no
//! new equilibration; `b`, `P` are constant).
//!
//! # Gradient
//!
//! [`GraspQp::gradient`] returns `d J_G* / d [theta, t_0, ..., t_{N-1}]` by the envelope
//! theorem from clarabel's primal and dual solution (see `envelope`). It is exact where the
//! optimal primal-dual pair is unique. It is undefined where it is not: where the tangential
//! forces are statically indeterminate (more contacts than equilibrium fixes them, with
//! friction cones not active), the interior-point method returns the central solution, and the
//! derivative with respect to `theta` through the preload row (3.1e) may then be one of several
//! one-sided values; and at the boundary of the feasible set, where `J_G*` grows without bound.
//! Infeasible QPs give [`QpError::Infeasible`] (the NLP turns it into an evaluation failure so
//! that Ipopt steps back, Sec. 3.4).

mod envelope;
mod fixed;
mod layout;
mod settings;
mod validity;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::Vector2;
use thiserror::Error;

pub use self::fixed::FixedSolve;
pub use self::settings::QpSettings;

use self::envelope::{metric_gradient, EnvelopeInput};
use self::layout::{col_cn, col_ct, Layout, COL_Q0, COL_R0, N_DISPLACEMENTS};
use super::problem::GraspObject;

/// Errors of the grasp QP.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum QpError {
    /// The object has no contacts.
    #[error("the object has no contacts")]
    NoContacts,
    /// The friction coefficient is negative or not finite.
    #[error("friction coefficient must be finite and >= 0, got {0}")]
    BadFriction(f64),
    /// The preload is not positive or not finite.
    #[error("preload F must be finite and > 0, got {0}")]
    BadPreload(f64),
    /// The wrench has a component that is not finite.
    #[error("the wrench must be finite, got {0:?}")]
    BadWrench([f64; 3]),
    /// A contact's edge is degenerate (zero length).
    #[error("contact {0} lies on a zero-length edge")]
    DegenerateEdge(usize),
    /// The number of edge positions `t` does not match the number of contacts.
    #[error("expected {expected} edge positions t, got {got}")]
    WrongContactCount {
        /// The object's number of contacts.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// `theta` or a `t` is not finite.
    #[error("theta and t must be finite")]
    NonFiniteParameter,
    /// Every contact is at the object's reference point, so `L = 0` and (3.2) is undefined.
    #[error("the characteristic length L is zero (all contacts at the object's origin)")]
    ZeroLength,
    /// The QP is infeasible: no preloaded equilibrium exists (Sec. 3.4).
    #[error("the grasp QP is infeasible")]
    Infeasible,
    /// clarabel stopped without a solution or an infeasibility certificate.
    #[error("the grasp QP solver stopped with status {0}")]
    SolverFailed(String),
    /// clarabel rejected the problem data (a bug if it happens).
    #[error("clarabel setup failed: {0}")]
    Setup(String),
    /// [`GraspQp::gradient`] was called without a successful solve before it.
    #[error("no successful solve to differentiate")]
    NotSolved,
}

/// The preload condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Preload {
    /// Problem (3.1): the force of jaw 0 on the object along its closing direction is `F`.
    Fixed(f64),
    /// Problem (3.5): `F` is free.
    Free,
}

/// The constant geometry of one contact (object frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ContactGeometry {
    /// Edge start `v_e`.
    pub start: Vector2<f64>,
    /// Edge vector `e_i = v_{e+1} - v_e`.
    pub edge: Vector2<f64>,
    /// Unit inward normal `n_i`.
    pub normal: Vector2<f64>,
    /// Tangent `t_i`, `n_i` turned +90 degrees.
    pub tangent: Vector2<f64>,
    /// Jaw index `j` (0 or 1).
    pub jaw: usize,
    /// `s_j`: +1 for jaw 0, -1 for jaw 1.
    pub closing_sign: f64,
}

/// The solution of one grasp QP.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// The grasp metric `J_G* = (r'r + q'q) / L^2` at the optimum, Eq. (3.2).
    pub grasp_metric: f64,
    /// The object displacement `r = [dx, dy, dtheta]` (object frame).
    pub r: [f64; 3],
    /// The jaw displacements `q = [q0, q1]` along their closing directions.
    pub q: [f64; 2],
    /// The normal contact forces `c_in` (on the object, along `n_i`), per contact.
    pub normal_forces: Vec<f64>,
    /// The tangential contact forces `c_it` (on the object, along `t_i`), per contact.
    pub tangent_forces: Vec<f64>,
    /// `[1, 0] J'c`: the force of jaw 0 on the object along its closing direction (equals `F`
    /// for Problem (3.1); the optimal `F` for Problem (3.5)).
    pub preload: f64,
    /// The characteristic length `L`.
    pub characteristic_length: f64,
    /// clarabel's iteration count.
    pub iterations: u32,
}

/// A reusable solver workspace for the grasp QP of one object: built once, re-solved for any
/// effector orientation `theta` and contact positions `t` with the same structure. It is
/// `Send`, so the QPs of several objects may run on different threads.
pub struct GraspQp {
    contacts: Vec<ContactGeometry>,
    layout: Layout,
    solver: DefaultSolver<f64>,
    b: Vec<f64>,
    settings: QpSettings,
    /// Contact points `p_i` at the last solve.
    points: Vec<[f64; 2]>,
    /// Effector x axis at the last solve.
    axis: [f64; 2],
    /// Whether the last solve succeeded (then `last_theta`, `last_t` are its parameters).
    solved: bool,
    /// `theta` of the last successful solve, for reuse by repeated calls.
    last_theta: f64,
    /// `t` of the last successful solve (allocated once).
    last_t: Vec<f64>,
    /// Whether the last successful solve held an active set ([`GraspQp::solve_fixed`]) instead
    /// of solving the QP itself.
    last_fixed: bool,
    /// The primal solution `[r, q, c]` of the last successful solve.
    x: Vec<f64>,
    /// The multipliers of every row of `A` at the last successful solve.
    z: Vec<f64>,
    /// Per friction-cone row (the non-negative cone, in row order): whether it is active at
    /// the last QP solve (its multiplier exceeds its slack).
    active: Vec<bool>,
    solution: QpSolution,
    /// The number of QPs solved by [`GraspQp::solve`] (cache misses).
    solves: usize,
}

impl std::fmt::Debug for GraspQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GraspQp")
            .field("contacts", &self.contacts)
            .field("settings", &self.settings)
            .field("solved", &self.solved)
            .finish_non_exhaustive()
    }
}

impl GraspQp {
    /// Builds the workspace for `object` with friction `mu`, the preload condition and the
    /// external wrench `w = [fx, fy, torque]` on the object (object frame). The structure is
    /// set up at the object's own contact `t` and `theta = 0`.
    ///
    /// # Errors
    /// [`QpError::NoContacts`], [`QpError::BadFriction`], [`QpError::BadPreload`],
    /// [`QpError::BadWrench`], [`QpError::DegenerateEdge`], [`QpError::Setup`].
    pub fn new(
        object: &GraspObject,
        friction: f64,
        preload: Preload,
        wrench: [f64; 3],
        settings: &QpSettings,
    ) -> Result<Self, QpError> {
        if object.contacts.is_empty() {
            return Err(QpError::NoContacts);
        }
        if !friction.is_finite() || friction < 0.0 {
            return Err(QpError::BadFriction(friction));
        }
        if let Preload::Fixed(f) = preload {
            if !f.is_finite() || f <= 0.0 {
                return Err(QpError::BadPreload(f));
            }
        }
        if wrench.iter().any(|w| !w.is_finite()) {
            return Err(QpError::BadWrench(wrench));
        }
        let mut contacts = Vec::with_capacity(object.contacts.len());
        for (i, c) in object.contacts.iter().enumerate() {
            let (v0, v1) = object.edge_points(c.edge);
            let edge = v1 - v0;
            if edge.norm() == 0.0 {
                return Err(QpError::DegenerateEdge(i));
            }
            let normal = object.inward_normal(c.edge);
            contacts.push(ContactGeometry {
                start: v0.coords,
                edge,
                normal,
                tangent: Vector2::new(-normal.y, normal.x),
                jaw: c.jaw.index(),
                closing_sign: c.jaw.closing_sign(),
            });
        }
        let n = contacts.len();
        let mut layout = Layout::new(&contacts, friction, matches!(preload, Preload::Fixed(_)));
        let t0: Vec<f64> = object.contacts.iter().map(|c| c.t).collect();
        let points: Vec<[f64; 2]> = contacts
            .iter()
            .zip(&t0)
            .map(|(c, &t)| point(c, t))
            .collect();
        let axis = [1.0, 0.0];
        layout.write_parameters(&contacts, axis, &points);

        // b: equilibrium -w, compliance 0, preload F, stick rows 0, friction rows 0.
        let mut b = vec![0.0; layout.n_rows()];
        for (bk, wk) in b.iter_mut().zip(wrench) {
            *bk = -wk;
        }
        if let (Some(row), Preload::Fixed(f)) = (layout.preload_row, preload) {
            b[row] = f;
        }

        let nv = layout.n_variables();
        // P = 2 I on [r, q] (upper triangle, CSC), empty columns for c.
        let mut p_colptr = Vec::with_capacity(nv + 1);
        p_colptr.extend(0..=N_DISPLACEMENTS);
        p_colptr.resize(nv + 1, N_DISPLACEMENTS);
        let p_matrix = CscMatrix::new(
            nv,
            nv,
            p_colptr,
            (0..N_DISPLACEMENTS).collect(),
            vec![2.0; N_DISPLACEMENTS],
        );
        let a_matrix = CscMatrix::new(
            layout.n_rows(),
            nv,
            layout.colptr.clone(),
            layout.rowval.clone(),
            layout.values.clone(),
        );
        let cones = [
            SupportedConeT::ZeroConeT(layout.m_eq),
            SupportedConeT::NonnegativeConeT(layout.m_in),
        ];
        let solver = DefaultSolver::new(
            &p_matrix,
            &vec![0.0; nv],
            &a_matrix,
            &b,
            &cones,
            settings.clarabel(),
        )
        .map_err(|e| QpError::Setup(e.to_string()))?;
        if !solver.is_data_update_allowed() {
            return Err(QpError::Setup(
                "clarabel does not allow data updates".into(),
            ));
        }

        let (nv, rows, m_in) = (layout.n_variables(), layout.n_rows(), layout.m_in);
        Ok(Self {
            contacts,
            layout,
            solver,
            b,
            settings: settings.clone(),
            points,
            axis,
            solved: false,
            last_theta: f64::NAN,
            last_t: vec![f64::NAN; n],
            last_fixed: false,
            x: vec![0.0; nv],
            z: vec![0.0; rows],
            active: vec![false; m_in],
            solution: QpSolution {
                grasp_metric: f64::NAN,
                r: [0.0; 3],
                q: [0.0; 2],
                normal_forces: vec![0.0; n],
                tangent_forces: vec![0.0; n],
                preload: f64::NAN,
                characteristic_length: f64::NAN,
                iterations: 0,
            },
            solves: 0,
        })
    }

    /// The number of QPs [`GraspQp::solve`] has solved (a repeated call at the parameters of
    /// the last successful solve is served from it and not counted).
    pub fn solve_count(&self) -> usize {
        self.solves
    }

    /// The number of contacts `N`.
    pub fn num_contacts(&self) -> usize {
        self.contacts.len()
    }

    /// Replaces the external wrench `w` (for example to evaluate Problem (3.5) at
    /// `[0, 0, +1]` and `[0, 0, -1]` with one workspace). Cheap: only `b` changes.
    ///
    /// # Errors
    /// [`QpError::BadWrench`] for non-finite components; [`QpError::Setup`] if clarabel
    /// refuses the update.
    pub fn set_wrench(&mut self, wrench: [f64; 3]) -> Result<(), QpError> {
        if wrench.iter().any(|w| !w.is_finite()) {
            return Err(QpError::BadWrench(wrench));
        }
        for (bk, wk) in self.b.iter_mut().zip(wrench) {
            *bk = -wk;
        }
        self.solver
            .update_b(&self.b)
            .map_err(|e| QpError::Setup(e.to_string()))?;
        self.solved = false;
        Ok(())
    }

    /// Solves the QP at effector orientation `theta` (relative to the object) and contact edge
    /// positions `t` (one per contact, in the object's contact order). A repeated call with the
    /// same arguments returns the stored solution without solving again.
    ///
    /// # Errors
    /// [`QpError::WrongContactCount`], [`QpError::NonFiniteParameter`], [`QpError::ZeroLength`],
    /// [`QpError::Infeasible`], [`QpError::SolverFailed`].
    pub fn solve(&mut self, theta: f64, t: &[f64]) -> Result<&QpSolution, QpError> {
        let n = self.contacts.len();
        if t.len() != n {
            return Err(QpError::WrongContactCount {
                expected: n,
                got: t.len(),
            });
        }
        if !theta.is_finite() || t.iter().any(|v| !v.is_finite()) {
            return Err(QpError::NonFiniteParameter);
        }
        if self.solved
            && !self.last_fixed
            && self.last_theta == theta
            && self.last_t.as_slice() == t
        {
            return Ok(&self.solution);
        }
        let length = self.set_parameters(theta, t)?;
        self.solver
            .update_A(&self.layout.values)
            .map_err(|e| QpError::Setup(e.to_string()))?;
        self.solves += 1;
        self.solver.solve();

        let sol = &self.solver.solution;
        match sol.status {
            SolverStatus::Solved => {}
            SolverStatus::AlmostSolved if self.settings.accept_almost_solved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(QpError::Infeasible)
            }
            other => return Err(QpError::SolverFailed(format!("{other:?}"))),
        }
        self.x.copy_from_slice(&sol.x);
        self.z.copy_from_slice(&sol.z);
        let m_eq = self.layout.m_eq;
        for (i, a) in self.active.iter_mut().enumerate() {
            *a = sol.z[m_eq + i] > sol.s[m_eq + i];
        }
        let iterations = sol.iterations;
        self.store_solution(theta, t, length, iterations, false);
        Ok(&self.solution)
    }

    /// Writes `theta` and `t` into the constraint matrix's values (not into the solver);
    /// returns the characteristic length `L`. Marks the workspace unsolved.
    fn set_parameters(&mut self, theta: f64, t: &[f64]) -> Result<f64, QpError> {
        self.solved = false;
        for (i, c) in self.contacts.iter().enumerate() {
            self.points[i] = point(c, t[i]);
        }
        let n = self.contacts.len();
        let length = self.points.iter().map(|p| p[0].hypot(p[1])).sum::<f64>() / n as f64;
        if length <= 0.0 {
            return Err(QpError::ZeroLength);
        }
        let (sin, cos) = theta.sin_cos();
        self.axis = [cos, sin];
        self.layout
            .write_parameters(&self.contacts, self.axis, &self.points);
        Ok(length)
    }

    /// Fills [`QpSolution`] from `self.x` and marks the workspace solved at `(theta, t)`.
    fn store_solution(&mut self, theta: f64, t: &[f64], length: f64, iterations: u32, fixed: bool) {
        let x = &self.x;
        let out = &mut self.solution;
        out.r = [x[COL_R0], x[COL_R0 + 1], x[COL_R0 + 2]];
        out.q = [x[COL_Q0], x[COL_Q0 + 1]];
        let s: f64 = x[..N_DISPLACEMENTS].iter().map(|v| v * v).sum();
        // Eq. (3.2).
        out.grasp_metric = s / (length * length);
        let mut preload = 0.0;
        for (i, c) in self.contacts.iter().enumerate() {
            out.normal_forces[i] = x[col_cn(i)];
            out.tangent_forces[i] = x[col_ct(i)];
            if c.jaw == 0 {
                preload += c.normal.dot(&Vector2::from(self.axis)) * x[col_cn(i)]
                    + c.tangent.dot(&Vector2::from(self.axis)) * x[col_ct(i)];
            }
        }
        out.preload = preload;
        out.characteristic_length = length;
        out.iterations = iterations;
        self.last_theta = theta;
        self.last_t.copy_from_slice(t);
        self.last_fixed = fixed;
        self.solved = true;
    }

    /// The grasp metric `J_G*(theta, t)`, Eq. (3.2) at the optimum of Problem (3.1)/(3.5).
    ///
    /// # Errors
    /// As [`GraspQp::solve`].
    pub fn grasp_metric(&mut self, theta: f64, t: &[f64]) -> Result<f64, QpError> {
        self.solve(theta, t).map(|s| s.grasp_metric)
    }

    /// The gradient `[dJ_G*/dtheta, dJ_G*/dt_0, ..., dJ_G*/dt_{N-1}]` at the last successful
    /// solve, by the envelope theorem from clarabel's dual variables (`L`'s dependence on `t`
    /// included). `grad` must have length `1 + N`. See the module docs for where it is undefined.
    ///
    /// # Errors
    /// [`QpError::NotSolved`] when the last solve failed or none was done;
    /// [`QpError::WrongContactCount`] for a wrong `grad` length.
    pub fn gradient(&self, grad: &mut [f64]) -> Result<(), QpError> {
        if !self.solved {
            return Err(QpError::NotSolved);
        }
        let n = self.contacts.len();
        if grad.len() != n + 1 {
            return Err(QpError::WrongContactCount {
                expected: n,
                got: grad.len().saturating_sub(1),
            });
        }
        metric_gradient(
            &EnvelopeInput {
                contacts: &self.contacts,
                x: &self.x,
                z: &self.z,
                preload_row: self.layout.preload_row,
                a: self.axis,
                p: &self.points,
                length: self.solution.characteristic_length,
                metric: self.solution.grasp_metric,
            },
            grad,
        );
        Ok(())
    }

    /// Solves at `(theta, t)` and writes the gradient (see [`GraspQp::gradient`]); returns
    /// `J_G*`.
    ///
    /// # Errors
    /// As [`GraspQp::solve`] and [`GraspQp::gradient`].
    pub fn metric_and_gradient(
        &mut self,
        theta: f64,
        t: &[f64],
        grad: &mut [f64],
    ) -> Result<f64, QpError> {
        let metric = self.grasp_metric(theta, t)?;
        self.gradient(grad)?;
        Ok(metric)
    }
}

/// The contact point `(1 - t) v_e + t v_{e+1} = v_e + t e_i`.
fn point(c: &ContactGeometry, t: f64) -> [f64; 2] {
    [c.start.x + t * c.edge.x, c.start.y + t * c.edge.y]
}

// The NLP may move workspaces to worker threads.
const _: fn() = || {
    fn assert_send<T: Send>() {}
    assert_send::<GraspQp>();
};

#[cfg(test)]
mod tests;
