//! The validated, typed contact-trajectory problem of thesis Chapter 2 (Sec. 2.1.1).
//!
//! Plain data: building one by hand (embedding) or from a file (`crate::io`) gives the same
//! value. Field docs state the conventions of the file contract.

use nalgebra::{Point2, Vector2};
use std::sync::Arc;

use crate::geometry::{Polygon, Pose};

/// The effector's planar degrees of freedom that the optimizer may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct DofSet {
    /// Translation along the world x axis.
    pub x: bool,
    /// Translation along the world y axis.
    pub y: bool,
    /// Rotation.
    pub theta: bool,
}

impl DofSet {
    /// All three planar DOFs.
    pub const ALL: DofSet = DofSet {
        x: true,
        y: true,
        theta: true,
    };

    /// The number of allowed DOFs, `N_d`.
    pub fn count(&self) -> usize {
        self.x as usize + self.y as usize + self.theta as usize
    }

    /// Whether pose coordinate `c` (0 = x, 1 = y, 2 = theta) may move.
    pub fn allows(&self, c: usize) -> bool {
        match c {
            0 => self.x,
            1 => self.y,
            2 => self.theta,
            _ => false,
        }
    }
}

/// The effector's motion limits and start (the `[effector]` table).
#[derive(Debug, Clone, PartialEq)]
pub struct EffectorSpec {
    /// The DOFs that may move; the others stay at `start`'s value at every step.
    pub dofs: DofSet,
    /// The effector pose at `k = 0` (world frame).
    pub start: Pose,
    /// When true the pose at `k = 0` is exactly `start`.
    pub fix_start: bool,
    /// Speed limit: `|p_E[k] - p_E[k-1]| <= h[k] * max_speed` (Eq. 2.3e).
    pub max_speed: Option<f64>,
    /// Turn-rate limit: `|theta_E[k] - theta_E[k-1]| <= h[k] * max_turn_rate` (Eq. 2.3f).
    pub max_turn_rate: Option<f64>,
}

/// A contact constraint at one step, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// The contact point `p_i^O[k]`, object frame.
    pub point_o: Point2<f64>,
    /// The unit contact tangent `d_i^O[k]`, object frame.
    pub tangent_o: Vector2<f64>,
}

/// One time step `k` of the object's trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// The object polygon `Psi^O[k]` in its own frame (shared between steps that repeat it).
    pub object: Arc<Polygon>,
    /// The object pose in the world at step `k`.
    pub pose: Pose,
    /// Time since the previous step, `h[k]` (> 0; unused at `k = 0`).
    pub h: f64,
    /// The contacts, the same count `N_c` at every step.
    pub contacts: Vec<Contact>,
}

/// One term of the user cost, `weight * J`.
#[derive(Debug, Clone, PartialEq)]
pub struct CostTerm {
    /// The term's weight (>= 0).
    pub weight: f64,
    /// Which term.
    pub kind: CostKind,
}

/// The built-in cost terms of Sec. 2.5.
#[derive(Debug, Clone, PartialEq)]
pub enum CostKind {
    /// `J_d = -sum_i sum_k phi[k](p_i^E[k])` (Sec. 2.5.2).
    Proximity,
    /// `J_y = sum_k ((p_E[k] - p_E[k-1]) . direction)^2` (Sec. 2.5.3); `direction` is a unit
    /// vector in the world frame.
    Motion {
        /// The penalized direction (unit, world frame).
        direction: Vector2<f64>,
    },
    /// `J_s = sum_{i in contacts} sum_k s_i[k]^2` (Eq. 2.4; `J_s0` with `contacts = [0]`).
    PathLength {
        /// The contacts whose path lengths count; `None` means all.
        contacts: Option<Vec<usize>>,
    },
    /// `J_const = 1` (Sec. 2.5.5): the solver only seeks feasibility.
    Constant,
}

/// How the motion is parameterized (Sec. 2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parameterization {
    /// Poses and path lengths are all variables; continuity is an equality constraint.
    Full,
    /// `N_d - N_c` free variables per step; the rest solved from continuity.
    Reduced,
    /// The solver chooses (see `crate::contact`).
    #[default]
    Auto,
}

/// Solver settings of a contact problem (the `[solver]` table).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverSpec {
    /// Full, reduced or automatic parameterization.
    pub parameterization: Parameterization,
    /// Ipopt's iteration limit. Default 3000.
    pub max_iterations: usize,
    /// Ipopt's convergence tolerance, also the `max_violation` bound for `solved`. Default 1e-8.
    pub tolerance: f64,
    /// Optional initial effector poses, `N_t + 1` of them.
    pub initial_guess: Option<Vec<Pose>>,
    /// When set, a first solve with the signed distances smoothed by a soft minimum of this
    /// radius (Appendix A's ridges), then the exact solve from its motion; the result is
    /// always the exact problem's. Default `None`.
    pub smoothing: Option<f64>,
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            parameterization: Parameterization::Auto,
            max_iterations: 3000,
            tolerance: 1e-8,
            initial_guess: None,
            smoothing: None,
        }
    }
}

/// A validated contact-trajectory problem (thesis Problem (2.3)).
#[derive(Debug, Clone, PartialEq)]
pub struct ContactProblem {
    /// Optional name, shown in figures.
    pub name: Option<String>,
    /// The effector's DOFs, start and rate limits.
    pub effector: EffectorSpec,
    /// Steps `k = 0..=N_t` (at least 2).
    pub steps: Vec<Step>,
    /// Obstacles, world frame, fixed in time.
    pub obstacles: Vec<Polygon>,
    /// Cost terms, summed; empty means a constant cost.
    pub cost: Vec<CostTerm>,
    /// Solver settings.
    pub solver: SolverSpec,
}

impl ContactProblem {
    /// `N_t`, the index of the last step.
    pub fn num_intervals(&self) -> usize {
        self.steps.len() - 1
    }

    /// `N_c`, the number of contacts at every step.
    pub fn num_contacts(&self) -> usize {
        self.steps[0].contacts.len()
    }
}
