//! The grasp QP with its active set held: the friction-cone rows (3.1f) that are active at a
//! solve of Problem (3.1)/(3.5) written as equalities, the others left out, so that the QP is
//! equality-constrained and its solution is the solution of one linear KKT system,
//!
//! ```text
//! [ P   A_E' ] [ x ]   [ 0   ]
//! [ A_E  0   ] [ z ] = [ b_E ]          (P = 2 I on [r, q], Sec. 3.2.2)
//! ```
//!
//! whose entries depend smoothly on `theta` and `t`: the metric (3.2) of this system, and its
//! envelope gradient (`envelope`, the same formula with the multipliers of the left-out rows
//! zero), are smooth wherever the system keeps its rank, also where the QP itself would change
//! its active set. Where the system is singular (tangential forces statically indeterminate,
//! e.g. two contacts on one face and two on the parallel opposite face) its minimum-norm
//! solution is taken (singular values below `1e-12` of the largest are dropped).
//!
//! The held solution is the QP's own solution exactly when it also satisfies the rest of the
//! QP's KKT conditions: the left-out rows hold (slack `b - A x >= 0`) and the held rows'
//! multipliers are those of inequalities (`z >= 0`, clarabel's sign: `P x + A'z = 0`). For a
//! convex QP these conditions suffice, so [`FixedSolve::margin`] `>= 0` proves that the metric
//! returned is `J_G*` at `(theta, t)`.

use nalgebra::{DMatrix, DVector};

use super::{GraspQp, QpError};

/// The result of [`GraspQp::solve_fixed`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedSolve {
    /// The metric (3.2) of the held system.
    pub metric: f64,
    /// The smallest of the left-out rows' slacks and the held rows' multipliers, each relative
    /// to the largest entry of its vector (or 1), and minus the held rows' residuals: `>= 0`
    /// when the held solution is the QP's solution (module docs), negative by how much it
    /// misses.
    pub margin: f64,
}

/// Singular values of the held KKT system below this fraction of the largest are dropped
/// (module docs).
pub(super) const HELD_CUTOFF: f64 = 1e-12;

/// The held KKT system at one parameter point (module docs).
pub(super) struct HeldSystem {
    /// The constraint matrix `A(theta, t)`, dense.
    pub a: DMatrix<f64>,
    /// The rows of `A` held as equalities: the zero cone's, then the active cone rows.
    pub held: Vec<usize>,
    /// `[P A_E'; A_E 0]`.
    pub kkt: DMatrix<f64>,
    /// `[0; b_E]`.
    pub rhs: DVector<f64>,
    /// The characteristic length `L`.
    pub length: f64,
}

impl GraspQp {
    /// Writes `(theta, t)` into `A` and assembles the held system with the cone rows marked
    /// in `active` held, after checking `t`'s and `active`'s lengths and that `(theta, t)` is finite.
    pub(super) fn held_system(
        &mut self,
        theta: f64,
        t: &[f64],
        active: &[bool],
    ) -> Result<HeldSystem, QpError> {
        let n = self.contacts.len();
        if t.len() != n || active.len() != self.layout.m_in {
            return Err(QpError::WrongContactCount {
                expected: n,
                got: t.len(),
            });
        }
        if !theta.is_finite() || t.iter().any(|v| !v.is_finite()) {
            return Err(QpError::NonFiniteParameter);
        }
        let length = self.set_parameters(theta, t)?;
        let (nv, rows, m_eq) = (
            self.layout.n_variables(),
            self.layout.n_rows(),
            self.layout.m_eq,
        );
        let a = self.dense(&self.layout.values, rows);
        let held: Vec<usize> = (0..m_eq)
            .chain((0..active.len()).filter(|&i| active[i]).map(|i| m_eq + i))
            .collect();
        let dim = nv + held.len();
        let mut kkt = DMatrix::<f64>::zeros(dim, dim);
        let mut rhs = DVector::<f64>::zeros(dim);
        for d in 0..super::N_DISPLACEMENTS {
            kkt[(d, d)] = 2.0;
        }
        for (j, &row) in held.iter().enumerate() {
            for col in 0..nv {
                kkt[(nv + j, col)] = a[(row, col)];
                kkt[(col, nv + j)] = a[(row, col)];
            }
            rhs[nv + j] = self.b[row];
        }
        Ok(HeldSystem {
            a,
            held,
            kkt,
            rhs,
            length,
        })
    }

    /// The dense `rows x n_variables` matrix of CSC `values` in `A`'s structure.
    pub(super) fn dense(&self, values: &[f64], rows: usize) -> DMatrix<f64> {
        let nv = self.layout.n_variables();
        let mut a = DMatrix::<f64>::zeros(rows, nv);
        for col in 0..nv {
            for k in self.layout.colptr[col]..self.layout.colptr[col + 1] {
                a[(self.layout.rowval[k], col)] = values[k];
            }
        }
        a
    }

    /// Per friction-cone row (3.1f) (the non-negative cone, in row order): whether it is active
    /// at the last solve of the QP itself ([`GraspQp::solve`]). `None` before a successful
    /// solve or when the last one held an active set.
    pub fn active_set(&self) -> Option<&[bool]> {
        (self.solved && !self.last_fixed).then_some(self.active.as_slice())
    }

    /// Solves the QP at `(theta, t)` with the friction-cone rows marked in `active` (one entry
    /// per row of the non-negative cone, as [`GraspQp::active_set`] gives) held as equalities
    /// and the others left out (module docs). The metric, [`GraspQp::gradient`] and the stored
    /// [`super::QpSolution`] then describe the held system.
    ///
    /// # Errors
    /// [`QpError::WrongContactCount`] (also for an `active` of the wrong length),
    /// [`QpError::NonFiniteParameter`], [`QpError::ZeroLength`]; [`QpError::SolverFailed`] when
    /// the linear system has no finite solution.
    pub fn solve_fixed(
        &mut self,
        theta: f64,
        t: &[f64],
        active: &[bool],
    ) -> Result<FixedSolve, QpError> {
        let system = self.held_system(theta, t, active)?;
        let HeldSystem {
            a,
            held,
            kkt,
            rhs,
            length,
        } = system;
        let nv = self.layout.n_variables();
        let svd = kkt.svd(true, true);
        let cutoff = HELD_CUTOFF * svd.singular_values.max();
        let y = svd
            .solve(&rhs, cutoff)
            .map_err(|e| QpError::SolverFailed(format!("held active set: {e}")))?;
        if y.iter().any(|v| !v.is_finite()) {
            return Err(QpError::SolverFailed(
                "held active set: no finite solution".into(),
            ));
        }
        self.x.copy_from_slice(&y.as_slice()[..nv]);
        self.z.fill(0.0);
        for (j, &row) in held.iter().enumerate() {
            self.z[row] = y[nv + j];
        }
        // The rest of the QP's KKT conditions (module docs).
        let m_eq = self.layout.m_eq;
        let x_scale = self.x.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let z_scale = self.z.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let ax = &a * DVector::from_column_slice(&self.x);
        // A singular system solved in the least-squares sense may miss its own rows.
        let b_scale = self.b.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let mut margin = held
            .iter()
            .map(|&row| -(self.b[row] - ax[row]).abs() / (b_scale * x_scale))
            .fold(f64::INFINITY, f64::min);
        for (i, &is_active) in active.iter().enumerate() {
            let row = m_eq + i;
            let m = if is_active {
                self.z[row] / z_scale
            } else {
                (self.b[row] - ax[row]) / x_scale
            };
            margin = margin.min(m);
        }
        self.store_solution(theta, t, length, 0, true);
        Ok(FixedSolve {
            metric: self.solution.grasp_metric,
            margin,
        })
    }
}
