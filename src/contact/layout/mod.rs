//! Where each optimization variable lives (thesis Sec. 2.4).
//!
//! Every constraint and cost is written over the *state* `z`: all effector poses
//! `E[k] = (x, y, theta)`, `k = 0..=N_t`, and all path-length parameters `s_i[k]`,
//! `k = 1..=N_t`. A layout maps the NLP's variables `x` to the state and gives `dz/dx`:
//!
//! - [`FullLayout`]: the allowed DOFs of every pose (not `E[0]` when `fix_start`) and every
//!   `s_i[k]` are variables; `dz/dx` is a selection. Continuity is an equality constraint.
//! - [`ReducedLayout`]: `N_d - N_c` free variables per step; the other `2 N_c` unknowns of the
//!   step (pose DOFs and `s_i[k]`) are solved from continuity given `E[k-1]`. `E[k]` then
//!   depends on the free variables of every step `<= k`: `dz/dx` is dense lower-triangular in
//!   steps, and so is every constraint and cost Jacobian in `x`.
//!
//! State indexing: pose coordinate `c` of step `k` is `z = 3 k + c`; `s_i[k]` is
//! `z = 3 (N_t + 1) + i N_t + (k - 1)`.

mod full;
mod linalg;
mod reduced;
mod step;

pub use full::FullLayout;
pub use reduced::{FreeVariable, ReducedLayout, ReducedOptions};

use crate::geometry::Pose;
use thiserror::Error;

/// Why a layout could not map variables to a state.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum LayoutError {
    /// The continuity solve of the reduced parameterization failed at a step (Newton did not
    /// converge or the dependent unknowns are not determined there).
    #[error("the reduced parameterization could not solve continuity at step {step}: {reason}")]
    Propagation {
        /// The step `k`.
        step: usize,
        /// What went wrong.
        reason: String,
    },
    /// The reduced parameterization needs `N_d > N_c` (or a free start pose).
    #[error("the reduced parameterization has no free variables (N_d = {n_d}, N_c = {n_c}, fixed start)")]
    NoFreeVariables {
        /// `N_d`.
        n_d: usize,
        /// `N_c`.
        n_c: usize,
    },
    /// `N_d < N_c`: continuity over-determines every step; only the full parameterization can
    /// express the problem.
    #[error("the reduced parameterization needs N_d >= N_c (N_d = {n_d}, N_c = {n_c})")]
    OverDetermined {
        /// `N_d`.
        n_d: usize,
        /// `N_c`.
        n_c: usize,
    },
}

/// The full state of a candidate motion: poses and path lengths.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// `E[k]`, `k = 0..=N_t`, world frame.
    pub poses: Vec<Pose>,
    /// `s_i[k]` stored at `i * N_t + (k - 1)`.
    pub s: Vec<f64>,
    n_t: usize,
    n_c: usize,
}

impl State {
    /// A state with the given poses and all `s_i[k] = 0`.
    pub fn new(poses: Vec<Pose>, n_c: usize) -> Self {
        let n_t = poses.len() - 1;
        Self {
            poses,
            s: vec![0.0; n_c * n_t],
            n_t,
            n_c,
        }
    }

    /// `N_t`.
    pub fn num_intervals(&self) -> usize {
        self.n_t
    }

    /// `N_c`.
    pub fn num_contacts(&self) -> usize {
        self.n_c
    }

    /// `s_i[k]`, `k >= 1`.
    #[inline]
    pub fn s(&self, i: usize, k: usize) -> f64 {
        self.s[i * self.n_t + k - 1]
    }

    /// Sets `s_i[k]`, `k >= 1`.
    #[inline]
    pub(crate) fn set_s(&mut self, i: usize, k: usize, v: f64) {
        self.s[i * self.n_t + k - 1] = v;
    }

    /// The number of state entries `3 (N_t + 1) + N_c N_t`.
    pub fn len(&self) -> usize {
        num_state(self.n_t, self.n_c)
    }

    /// Never empty (at least two poses).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// The number of state entries.
#[inline]
pub(crate) fn num_state(n_t: usize, n_c: usize) -> usize {
    3 * (n_t + 1) + n_c * n_t
}

/// State index of pose coordinate `c` (0 = x, 1 = y, 2 = theta) of step `k`.
#[inline]
pub(crate) fn pose_z(k: usize, c: usize) -> usize {
    3 * k + c
}

/// State index of `s_i[k]`.
#[inline]
pub(crate) fn s_z(n_t: usize, i: usize, k: usize) -> usize {
    3 * (n_t + 1) + i * n_t + k - 1
}

/// Sets pose coordinate `c` of `p`.
#[inline]
pub(crate) fn set_coord(p: &mut Pose, c: usize, v: f64) {
    match c {
        0 => p.x = v,
        1 => p.y = v,
        _ => p.theta = v,
    }
}

/// Pose coordinate `c` of `p`.
#[inline]
pub(crate) fn coord(p: &Pose, c: usize) -> f64 {
    match c {
        0 => p.x,
        1 => p.y,
        _ => p.theta,
    }
}

/// A parameterization: the map `x -> z` and its derivative.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per NLP, never moved in a loop
pub enum Layout {
    /// Sec. 2.4's Problem (2.3) as written.
    Full(FullLayout),
    /// Sec. 2.4's reduced motion parameterization.
    Reduced(ReducedLayout),
}

impl Layout {
    /// The number of NLP variables.
    pub fn num_variables(&self) -> usize {
        match self {
            Layout::Full(l) => l.num_variables(),
            Layout::Reduced(l) => l.num_variables(),
        }
    }

    /// True for the full parameterization (continuity is then a constraint).
    pub fn is_full(&self) -> bool {
        matches!(self, Layout::Full(_))
    }

    /// Maps `x` to the state (and, for the reduced layout, its derivative).
    ///
    /// # Errors
    /// [`LayoutError::Propagation`] when a reduced continuity solve fails.
    pub fn set_x(&mut self, x: &[f64]) -> Result<(), LayoutError> {
        match self {
            Layout::Full(l) => {
                l.set_x(x);
                Ok(())
            }
            Layout::Reduced(l) => l.set_x(x),
        }
    }

    /// The state of the last [`Layout::set_x`].
    pub fn state(&self) -> &State {
        match self {
            Layout::Full(l) => l.state(),
            Layout::Reduced(l) => l.state(),
        }
    }

    /// The variables that can influence state entry `z` (setup time; allocation is fine).
    pub fn z_columns(&self, z: usize, out: &mut Vec<usize>) {
        match self {
            Layout::Full(l) => out.extend(l.column_of(z)),
            Layout::Reduced(l) => out.extend(0..l.prefix_of(z)),
        }
    }

    /// Adds `coeff * dz/dx` to the dense row `row` (length `num_variables`). Touches only the
    /// columns listed by [`Layout::z_columns`].
    #[inline]
    pub(crate) fn add_z(&self, z: usize, coeff: f64, row: &mut [f64]) {
        match self {
            Layout::Full(l) => {
                if let Some(j) = l.column_of(z) {
                    row[j] += coeff;
                }
            }
            Layout::Reduced(l) => l.add_z(z, coeff, row),
        }
    }

    /// `grad_x = (dz/dx)^T grad_z`.
    pub(crate) fn pullback(&self, grad_z: &[f64], grad_x: &mut [f64]) {
        grad_x.fill(0.0);
        match self {
            Layout::Full(l) => {
                for (z, &g) in grad_z.iter().enumerate() {
                    if let Some(j) = l.column_of(z) {
                        grad_x[j] += g;
                    }
                }
            }
            Layout::Reduced(l) => {
                for (z, &g) in grad_z.iter().enumerate() {
                    if g != 0.0 {
                        l.add_z(z, g, grad_x);
                    }
                }
            }
        }
    }
}
