//! The gripper design result in the file contract's shape (`DIR/solution.json` of a
//! `kind = "grasp"` problem).

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use crate::geometry::Pose;
use crate::io::point_serde;
use crate::nlp::linear_solver::LinearSolver;
use crate::nlp::{Residuals, Status, Termination};

/// `{"kind": "grasp", "runs", "seconds", "solutions": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspSolution {
    /// Always `"grasp"`.
    pub kind: String,
    /// Number of NLP runs behind this result (all shards).
    pub runs: usize,
    /// Seconds: the sum of the runs' own times (the CLI may overwrite it with wall time).
    pub seconds: f64,
    /// Set when the multi-start stopped before every run was done: `interrupted` (a stop on
    /// request) or `time_limit`; the designs are those of the runs done.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<Status>,
    /// Set when no design exists because the problem has none: why (an object whose contacts
    /// the program chooses admits no stable grasp, [`crate::grasp::auto`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub infeasible: Option<String>,
    /// Set when no design exists because every run done failed (a start, the NLP or the
    /// exact check) and the problem is not known to be infeasible: the first kept failed
    /// run's reason, as `run N: why`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
    /// The kept designs, best first: usable (`solved`, `feasible`) and complete designs, then
    /// usable designs without jaws, then the rest; each class by cost. Design `N` (from 1) is
    /// `grasp-N.svg` and `effopt export --rank N`.
    pub solutions: Vec<GripperSolution>,
}

impl GraspSolution {
    /// The reported design (`solutions[0]`) when it is usable and complete and the multi-start
    /// was not interrupted: what decides the exit status.
    pub fn usable_best(&self) -> Option<&GripperSolution> {
        if self.stopped == Some(Status::Interrupted) {
            return None;
        }
        self.solutions.first().filter(|s| s.is_usable())
    }
}

/// One gripper: its cost, status and per-object grasps and the two jaw polygons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GripperSolution {
    /// The multi-start run that found the design.
    pub run: usize,
    /// The NLP objective (3.4a) at the design, in internal units (dimensionless: see
    /// [`crate::grasp::scale`]).
    pub cost: f64,
    /// The design's own status ([`crate::nlp::classify`]).
    pub status: Status,
    /// Whether both jaw polygons were built; a design without them ranks after every complete
    /// one and `reason` says why.
    pub complete: bool,
    /// Ipopt's status and the stopping rule that ended the design's run.
    pub termination: Termination,
    /// The NLP's KKT residuals at the design (internal units).
    pub residuals: Residuals,
    /// Ipopt iterations of the design's run.
    pub iterations: usize,
    /// The linear solver of the design's run (absent in files written before the field
    /// existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_solver: Option<LinearSolver>,
    /// The largest violation `max(0, -phi)` of the non-penetration constraints (3.4b), in the
    /// file's length unit.
    pub max_violation: f64,
    /// Why the design is not usable or not complete, in words; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// One entry per object.
    pub grasps: Vec<GraspRecord>,
    /// The two jaw polygons, each in its own jaw frame; absent when they were not built.
    #[serde(
        default,
        with = "point_serde::jaw_pair",
        skip_serializing_if = "Option::is_none"
    )]
    pub jaws: Option<[Vec<Point2<f64>>; 2]>,
}

/// The grasp of one object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspRecord {
    /// The effector pose in the world `[x, y, theta]`.
    pub effector: Pose,
    /// The jaw opening `gamma`.
    pub opening: f64,
    /// The contacts' edge positions.
    pub t: Vec<f64>,
    /// The object's grasp metric term of the cost, in internal units: `J_G*` (Problem (3.1)),
    /// or for torque robustness the sum of Problem (3.5) at `+-` unit torque; `null` where
    /// infeasible.
    pub quality: Option<f64>,
    /// For an object whose contacts the program chose (`contacts = "auto"`): the contacts the
    /// design uses, in the order of `t`. Absent for hand-placed objects.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<Vec<AssignedContact>>,
}

/// A contact chosen by the program: the edge (as written in the file) and the jaw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AssignedContact {
    /// The edge index, vertex `edge` to vertex `edge + 1` as written.
    pub edge: usize,
    /// The jaw, 0 or 1.
    pub jaw: usize,
}

impl GripperSolution {
    /// Whether the design may be used: status `solved` or `feasible`, and both jaws built.
    pub fn is_usable(&self) -> bool {
        self.status.is_usable() && self.complete && self.jaws.is_some()
    }

    /// The per-object configurations of this gripper (effector pose, opening, `t`).
    pub fn configurations(&self) -> Vec<crate::grasp::config::ObjectGrasp> {
        self.grasps
            .iter()
            .map(|g| crate::grasp::config::ObjectGrasp {
                effector: g.effector,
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
            stopped: None,
            infeasible: None,
            failed: None,
            solutions,
        }
    }
}
