//! The gripper design result in the file contract's shape (`DIR/solution.json` of a
//! `kind = "grasp"` problem).

use serde::{Deserialize, Serialize};

use crate::nlp::Status;

/// `{"kind": "grasp", "runs", "seconds", "solutions": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspSolution {
    /// Always `"grasp"`.
    pub kind: String,
    /// Number of NLP runs behind this result (all shards).
    pub runs: usize,
    /// Seconds: the sum of the runs' own times (the CLI may overwrite it with wall time).
    pub seconds: f64,
    /// The best solutions, sorted by cost (best first).
    pub solutions: Vec<GripperSolution>,
}

/// One gripper: its cost, status and per-object grasps and the two jaw polygons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperSolution {
    /// The NLP objective (3.4a) at the solution.
    pub cost: f64,
    /// The run's status; never `solved` when `max_violation` exceeds the tolerance.
    pub status: Status,
    /// The largest violation `max(0, -phi)` of the non-penetration constraints (3.4b).
    pub max_violation: f64,
    /// One entry per object.
    pub grasps: Vec<GraspRecord>,
    /// The two jaw polygons, each in its own jaw frame; absent when they were not built.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaws: Option<[Vec<[f64; 2]>; 2]>,
}

/// The grasp of one object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspRecord {
    /// The effector pose in the world `[x, y, theta]`.
    pub effector: [f64; 3],
    /// The jaw opening `gamma`.
    pub opening: f64,
    /// The contacts' edge positions.
    pub t: Vec<f64>,
    /// The object's grasp metric term of the cost: `J_G*` (Problem (3.1)), or for torque
    /// robustness the sum of Problem (3.5) at `+-` unit torque; `null` where infeasible.
    pub quality: Option<f64>,
}

impl GripperSolution {
    /// The per-object configurations of this gripper (effector pose, opening, `t`).
    pub fn configurations(&self) -> Vec<crate::grasp::config::ObjectGrasp> {
        self.grasps
            .iter()
            .map(|g| crate::grasp::config::ObjectGrasp {
                effector: crate::geometry::Pose::from_array(g.effector),
                opening: g.opening,
                t: g.t.clone(),
            })
            .collect()
    }
}

impl GraspSolution {
    /// An empty result shell.
    pub fn new(runs: usize, seconds: f64, solutions: Vec<GripperSolution>) -> Self {
        Self {
            kind: "grasp".to_owned(),
            runs,
            seconds,
            solutions,
        }
    }
}
