//! [`QpSettings`]: the clarabel settings of every grasp QP, with a documented default per
//! field.

use clarabel::solver::DefaultSettings;

/// Settings of the clarabel interior-point solver used for every QP.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSettings {
    /// Absolute duality-gap tolerance. Default `1e-10` (tighter than clarabel's `1e-8` so that
    /// the envelope gradient agrees with the value to many digits).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance. Default `1e-10`.
    pub tol_gap_rel: f64,
    /// Primal and dual feasibility tolerance. Default `1e-10`.
    pub tol_feas: f64,
    /// Iteration limit. Default `100` (these QPs take 8-20 iterations).
    pub max_iter: u32,
    /// Whether clarabel's reduced-accuracy `AlmostSolved` counts as solved. Default `true`:
    /// it happens only very close to the infeasible boundary, where the metric is huge anyway.
    pub accept_almost_solved: bool,
}

impl Default for QpSettings {
    fn default() -> Self {
        Self {
            tol_gap_abs: 1e-10,
            tol_gap_rel: 1e-10,
            tol_feas: 1e-10,
            max_iter: 100,
            accept_almost_solved: true,
        }
    }
}

impl QpSettings {
    pub(super) fn clarabel(&self) -> DefaultSettings<f64> {
        DefaultSettings {
            verbose: false,
            max_iter: self.max_iter,
            tol_gap_abs: self.tol_gap_abs,
            tol_gap_rel: self.tol_gap_rel,
            tol_feas: self.tol_feas,
            // Needed for in-place data updates (clarabel refuses them otherwise).
            presolve_enable: false,
            input_sparse_dropzeros: false,
            // One thread: the NLP may run QPs of several objects in parallel.
            max_threads: 1,
            ..DefaultSettings::default()
        }
    }
}
