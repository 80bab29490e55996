//! The solution of a contact-trajectory problem, serialized exactly as the file contract's
//! `solution.json` (`kind = "contact"`).

use serde::{Deserialize, Serialize};

use crate::contact::kinematics::Kinematics;
use crate::contact::layout::State;
use crate::nlp::Status;

/// The `kind` tag of a contact solution: always `"contact"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ContactKind {
    /// `"contact"`.
    #[default]
    #[serde(rename = "contact")]
    Contact,
}

/// A solved (or attempted) contact-trajectory problem, field for field the contract's
/// `solution.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSolution {
    /// Always `"contact"`.
    pub kind: ContactKind,
    /// How the solve ended; `solved` only when Ipopt converged *and* `max_violation` is within
    /// the problem's tolerance.
    pub status: Status,
    /// The cost `J` at the final iterate.
    pub objective: f64,
    /// Ipopt iterations.
    pub iterations: usize,
    /// Wall time of the whole solve (setup and Ipopt), seconds.
    pub seconds: f64,
    /// The largest of the continuity residual norm, `-phi` (non-penetration and obstacles) and
    /// the rate-limit excess, over all contacts and steps (0 when all hold).
    pub max_violation: f64,
    /// The effector poses `[x, y, theta]`, `k = 0..=N_t`, world frame.
    pub effector: Vec<[f64; 3]>,
    /// Per contact, `s_i[k]` for `k = 1..=N_t`.
    pub path_length: Vec<Vec<f64>>,
    /// Per contact, the contact point in the effector frame `p_i^E[k]`, `k = 0..=N_t`: the
    /// discretized effector contact surfaces.
    pub surfaces: Vec<Vec<[f64; 2]>>,
}

impl ContactSolution {
    /// The solution's motion data from a state (status and figures filled in by the caller).
    pub(crate) fn from_state(kin: &Kinematics, state: &State) -> Self {
        let n_t = state.num_intervals();
        let n_c = state.num_contacts();
        Self {
            kind: ContactKind::Contact,
            status: Status::Failed,
            objective: f64::NAN,
            iterations: 0,
            seconds: 0.0,
            max_violation: f64::NAN,
            effector: state.poses.iter().map(|p| p.to_array()).collect(),
            path_length: (0..n_c)
                .map(|i| (1..=n_t).map(|k| state.s(i, k)).collect())
                .collect(),
            surfaces: (0..n_c)
                .map(|i| {
                    (0..=n_t)
                        .map(|k| {
                            let p = kin.point_e(&state.poses[k], i, k);
                            [p.x, p.y]
                        })
                        .collect()
                })
                .collect(),
        }
    }
}
