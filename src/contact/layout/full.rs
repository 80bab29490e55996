//! The full parameterization of Problem (2.3): poses and path lengths are all variables.

use super::{num_state, pose_z, s_z, set_coord, State};
use crate::geometry::Pose;

/// Variables, step-major (which keeps the constraint Jacobian banded where it is sparse):
/// for `k = 0..=N_t`, the allowed DOFs of `E[k]` in the order `x, y, theta` (none at `k = 0`
/// when the start is fixed), then `s_0[k] .. s_{N_c-1}[k]` (from `k = 1`).
#[derive(Debug, Clone)]
pub struct FullLayout {
    z_to_x: Vec<Option<usize>>,
    x_to_z: Vec<usize>,
    state: State,
}

impl FullLayout {
    /// The layout for `dofs` (allowed pose coordinates, ascending), starting from `state`
    /// (whose non-variable coordinates stay fixed forever).
    pub fn new(dofs: &[usize], fix_start: bool, state: State) -> Self {
        let n_t = state.num_intervals();
        let n_c = state.num_contacts();
        let mut z_to_x = vec![None; num_state(n_t, n_c)];
        let mut x_to_z = Vec::new();
        for k in 0..=n_t {
            if k > 0 || !fix_start {
                for &c in dofs {
                    z_to_x[pose_z(k, c)] = Some(x_to_z.len());
                    x_to_z.push(pose_z(k, c));
                }
            }
            if k > 0 {
                for i in 0..n_c {
                    z_to_x[s_z(n_t, i, k)] = Some(x_to_z.len());
                    x_to_z.push(s_z(n_t, i, k));
                }
            }
        }
        Self {
            z_to_x,
            x_to_z,
            state,
        }
    }

    /// The number of variables.
    pub fn num_variables(&self) -> usize {
        self.x_to_z.len()
    }

    /// The variable that is state entry `z`, if any.
    #[inline]
    pub(crate) fn column_of(&self, z: usize) -> Option<usize> {
        self.z_to_x[z]
    }

    /// Writes `x` into the state.
    pub fn set_x(&mut self, x: &[f64]) {
        let n_pose = 3 * (self.state.num_intervals() + 1);
        for (&z, &v) in self.x_to_z.iter().zip(x) {
            if z < n_pose {
                set_coord(&mut self.state.poses[z / 3], z % 3, v);
            } else {
                self.state.s[z - n_pose] = v;
            }
        }
    }

    /// The variables of a state (the inverse of [`FullLayout::set_x`]).
    pub(crate) fn x_of(&self, state: &State) -> Vec<f64> {
        let n_pose = 3 * (state.num_intervals() + 1);
        self.x_to_z
            .iter()
            .map(|&z| {
                if z < n_pose {
                    let p: &Pose = &state.poses[z / 3];
                    super::coord(p, z % 3)
                } else {
                    state.s[z - n_pose]
                }
            })
            .collect()
    }

    /// The current state.
    pub fn state(&self) -> &State {
        &self.state
    }
}
