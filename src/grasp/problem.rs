//! The validated, typed grasp problems of thesis Chapter 3: the grasp-quality evaluation
//! (Sec. 3.2) and the gripper design problem (Secs. 3.1-3.4).
//!
//! Conventions (the file contract): edge `e` runs from vertex `e` to vertex `(e + 1) mod n` *as
//! written in the file* (so the polygon's stored counter-clockwise order is not used for edge
//! indices; [`GraspObject::edge_points`] resolves them). The contact point is
//! `(1 - t) v_e + t v_{e+1}`; its normal points into the object; its tangent is the normal turned
//! +90 degrees. Jaw 0 closes along +x of the effector frame, jaw 1 along -x.

use nalgebra::{Point2, Vector2};

use crate::geometry::{Polygon, Pose};

/// Which jaw a contact belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Jaw {
    /// Jaw 0, closing along +x of the effector frame.
    Zero,
    /// Jaw 1, closing along -x of the effector frame.
    One,
}

impl Jaw {
    /// The jaw's index, 0 or 1.
    pub fn index(self) -> usize {
        match self {
            Jaw::Zero => 0,
            Jaw::One => 1,
        }
    }

    /// The sign of the jaw's closing direction along the effector's x axis (+1 or -1).
    pub fn closing_sign(self) -> f64 {
        match self {
            Jaw::Zero => 1.0,
            Jaw::One => -1.0,
        }
    }
}

/// A contact on an object edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EdgeContact {
    /// The edge index as written in the file (vertex `edge` to vertex `edge + 1`).
    pub edge: usize,
    /// Position along the edge in `[0, 1]` (for design problems: the initial guess).
    pub t: f64,
    /// The jaw that touches this contact.
    pub jaw: Jaw,
}

/// An object with its input vertex order kept for edge indexing.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspObject {
    /// The validated polygon (stored counter-clockwise), object frame.
    pub polygon: Polygon,
    /// The vertices exactly as written in the file (edge indices refer to this order).
    pub vertices_as_written: Vec<Point2<f64>>,
    /// The contacts.
    pub contacts: Vec<EdgeContact>,
}

impl GraspObject {
    /// The endpoints `(v_e, v_{e+1})` of edge `e` in the written order.
    pub fn edge_points(&self, e: usize) -> (Point2<f64>, Point2<f64>) {
        let n = self.vertices_as_written.len();
        (
            self.vertices_as_written[e % n],
            self.vertices_as_written[(e + 1) % n],
        )
    }

    /// The contact point `(1 - t) v_e + t v_{e+1}` in the object frame.
    pub fn contact_point(&self, e: usize, t: f64) -> Point2<f64> {
        let (a, b) = self.edge_points(e);
        Point2::from(a.coords * (1.0 - t) + b.coords * t)
    }

    /// The unit inward normal of edge `e` (object frame).
    pub fn inward_normal(&self, e: usize) -> Vector2<f64> {
        let (a, b) = self.edge_points(e);
        let d = (b - a).normalize();
        // Turned +90 degrees the edge direction points left of it: inside for a
        // counter-clockwise written order, outside for a clockwise one.
        let left = Vector2::new(-d.y, d.x);
        if self.polygon.was_reversed() {
            -left
        } else {
            left
        }
    }
}

/// An evaluation of grasp quality alone (`kind = "grasp-quality"`, Sec. 3.2).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspQualityProblem {
    /// Friction coefficient `mu` (>= 0).
    pub friction: f64,
    /// Preload `F` (> 0): the force of jaw 0 on the object along its closing direction.
    pub preload: f64,
    /// External wrench `[fx, fy, torque]` on the object, object frame.
    pub wrench: [f64; 3],
    /// When true, Problem (3.5): `F` is a variable and `preload` is ignored.
    pub free_preload: bool,
    /// The objects, each with the effector orientation relative to it.
    pub objects: Vec<QualityObject>,
}

/// One object of a grasp-quality evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct QualityObject {
    /// The object and its contacts (with their `t`).
    pub object: GraspObject,
    /// The effector orientation relative to the object, `theta_E - theta_O`.
    pub theta: f64,
}

/// The parallel-jaw gripper's cost term `J_P` (Sec. 3.5.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GripperCost {
    /// `J_PC`, the compact-gripper cost.
    Compact,
    /// No `J_P`: only the grasp metrics.
    None,
}

/// One object of a gripper design problem.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignObject {
    /// The object and its contacts (`t` is the initial guess).
    pub object: GraspObject,
    /// The object pose in the world.
    pub pose: Pose,
    /// Whether each contact's `t` was given in the file (else the solver chooses a guess).
    pub t_given: Vec<bool>,
    /// When set, the contacts are chosen by the program (`contacts = "auto"`): `object.contacts`
    /// and `t_given` are empty in the problem as read, and each run assigns them
    /// ([`crate::grasp::auto`]).
    pub auto: Option<AutoContacts>,
}

/// Contacts left to the program: how many contacts each jaw has (`contacts = { auto = [n_0,
/// n_1] }`; `contacts = "auto"` is [`AutoContacts::DEFAULT`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct AutoContacts {
    /// Contacts on jaw 0 and on jaw 1, each in `1..=AutoContacts::MAX_PER_JAW`.
    pub per_jaw: [usize; 2],
}

impl AutoContacts {
    /// `contacts = "auto"`: two contacts per jaw, as in the thesis's examples (Sec. 3.5).
    pub const DEFAULT: AutoContacts = AutoContacts { per_jaw: [2, 2] };
    /// The most contacts a jaw may have in auto mode.
    pub const MAX_PER_JAW: usize = 4;
}

/// A gripper design problem (`kind = "grasp"`, Problem (3.4)).
#[derive(Debug, Clone, PartialEq)]
pub struct GraspProblem {
    /// Optional name, shown in figures.
    pub name: Option<String>,
    /// Friction coefficient `mu`.
    pub friction: f64,
    /// Preload `F`.
    pub preload: f64,
    /// When true, the cost uses Problem (3.5) at `w = [0,0,+1]` and `[0,0,-1]` (Sec. 3.5.2).
    pub torque_robust: bool,
    /// External wrench, used when `torque_robust` is false.
    pub wrench: [f64; 3],
    /// The `J_P` term.
    pub cost: GripperCost,
    /// Its weight `w`.
    pub cost_weight: f64,
    /// Number of NLP runs from randomized initial guesses.
    pub restarts: usize,
    /// Number of best solutions reported.
    pub keep: usize,
    /// Seed of the randomized starts.
    pub seed: u64,
    /// The edge margin `f` of `[robustness] margin` (`0 <= f < 0.5`, default 0): every
    /// contact's `t` is bounded to `[f, 1 - f]`, keeping contacts a fraction `f` of their
    /// edge's length away from its ends (docs/robustness.md).
    pub margin: f64,
    /// The objects to grasp.
    pub objects: Vec<DesignObject>,
}

impl GraspProblem {
    /// The bounds `[f, 1 - f]` of every contact's edge position `t` (`f` the
    /// [`margin`](GraspProblem::margin)): `0 <= t <= 1` of Problem (3.4) tightened by it.
    pub fn t_bounds(&self) -> (f64, f64) {
        (self.margin, 1.0 - self.margin)
    }

    /// `t` moved to the nearest point of [`GraspProblem::t_bounds`].
    pub fn clamp_t(&self, t: f64) -> f64 {
        let (lo, hi) = self.t_bounds();
        t.max(lo).min(hi)
    }
}
