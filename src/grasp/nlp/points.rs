//! The NLP's variable layout and the jaw-frame points with their derivatives (Sec. 3.1.1).
//!
//! Variables of object `k`, in order: `x_E[k], y_E[k], theta_E[k], gamma[k]` (the effector pose
//! in the world and the jaw opening), then `t_i[k]` for its contacts in input order.
//!
//! A point `X` of object `k` (object frame) in jaw `j`'s frame is
//! `p = R(-theta_E)(R(theta_O) X + p_O - p_E) + s_j (gamma / 2) e_x` (jaw 0's frame is `E`
//! moved by `-gamma/2` along `E`'s x, jaw 1's by `+gamma/2`; `s_0 = +1`, `s_1 = -1`).

use nalgebra::{Point2, Vector2};

use super::swept::Velocity;
use crate::geometry::Pose;
use crate::grasp::config::ObjectGrasp;
use crate::grasp::problem::GraspProblem;

/// Number of configuration variables per object: `x_E, y_E, theta_E, gamma`.
pub const POSE_VARS: usize = 4;

/// Where each object's variables sit in the NLP vector.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VariableLayout {
    offsets: Vec<usize>,
    contacts: Vec<usize>,
    n: usize,
}

impl VariableLayout {
    /// The layout of `problem`'s variables.
    pub fn new(problem: &GraspProblem) -> Self {
        let mut offsets = Vec::with_capacity(problem.objects.len());
        let mut contacts = Vec::with_capacity(problem.objects.len());
        let mut n = 0;
        for o in &problem.objects {
            offsets.push(n);
            contacts.push(o.object.contacts.len());
            n += POSE_VARS + o.object.contacts.len();
        }
        Self {
            offsets,
            contacts,
            n,
        }
    }

    /// Total number of variables.
    pub fn len(&self) -> usize {
        self.n
    }

    /// True without objects.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Number of objects.
    pub fn objects(&self) -> usize {
        self.offsets.len()
    }

    /// Number of contacts of object `k`.
    pub fn contacts(&self, k: usize) -> usize {
        self.contacts[k]
    }

    /// Index of `x_E[k]` (then `y_E`, `theta_E`, `gamma` follow).
    pub fn pose(&self, k: usize) -> usize {
        self.offsets[k]
    }

    /// Index of `theta_E[k]`.
    pub fn theta(&self, k: usize) -> usize {
        self.offsets[k] + 2
    }

    /// Index of `gamma[k]`.
    pub fn gamma(&self, k: usize) -> usize {
        self.offsets[k] + 3
    }

    /// Index of `t_i[k]`.
    pub fn t(&self, k: usize, i: usize) -> usize {
        self.offsets[k] + POSE_VARS + i
    }

    /// The per-object configurations encoded in `x`.
    pub fn grasps(&self, x: &[f64]) -> Vec<ObjectGrasp> {
        (0..self.objects())
            .map(|k| {
                let o = self.pose(k);
                ObjectGrasp {
                    effector: Pose::new(x[o], x[o + 1], x[o + 2]),
                    opening: x[o + 3],
                    t: x[self.t(k, 0)..self.t(k, 0) + self.contacts[k]].to_vec(),
                }
            })
            .collect()
    }

    /// Writes the configurations into `x` (the inverse of [`VariableLayout::grasps`]).
    pub fn write(&self, grasps: &[ObjectGrasp], x: &mut [f64]) {
        for (k, g) in grasps.iter().enumerate() {
            let o = self.pose(k);
            x[o] = g.effector.x;
            x[o + 1] = g.effector.y;
            x[o + 2] = g.effector.theta;
            x[o + 3] = g.opening;
            x[self.t(k, 0)..self.t(k, 0) + self.contacts[k]].copy_from_slice(&g.t);
        }
    }
}

/// The map from object `k`'s frame to jaw `j`'s frame at the current variables, with derivatives.
#[derive(Debug, Clone, Copy)]
pub struct JawMap {
    /// `R(theta_O - theta_E)`: object frame directions into the jaw frame.
    rot: nalgebra::Matrix2<f64>,
    /// `R(-theta_E)`.
    rot_e: nalgebra::Matrix2<f64>,
    /// `R(-theta_E)(p_O - p_E)`.
    origin_e: Vector2<f64>,
    /// `s_j gamma / 2`.
    offset: f64,
    sign: f64,
}

impl JawMap {
    /// The map for object pose `object` and configuration `(x_E, y_E, theta_E, gamma)`, jaw
    /// closing sign `sign` (`s_j`).
    pub fn new(object: &Pose, cfg: &[f64], sign: f64) -> Self {
        let rot_e = crate::geometry::rotation(-cfg[2]);
        let rot = crate::geometry::rotation(object.theta - cfg[2]);
        let origin_e = rot_e * Vector2::new(object.x - cfg[0], object.y - cfg[1]);
        Self {
            rot,
            rot_e,
            origin_e,
            offset: sign * 0.5 * cfg[3],
            sign,
        }
    }

    /// The jaw-frame image of the object-frame point `p_o` and its velocity.
    pub fn map(&self, p_o: &Point2<f64>) -> (Point2<f64>, Velocity) {
        let e = self.rot * p_o.coords + self.origin_e;
        let p = Point2::new(e.x + self.offset, e.y);
        let r = &self.rot_e;
        // d/dp_E = -R(-theta_E); d/dtheta_E = (e_y, -e_x); d/dgamma = (s_j / 2, 0).
        let vel = Velocity::new(
            -r[(0, 0)],
            -r[(0, 1)],
            e.y,
            0.5 * self.sign,
            -r[(1, 0)],
            -r[(1, 1)],
            -e.x,
            0.0,
        );
        (p, vel)
    }

    /// An object-frame direction in the jaw frame (`R(theta_O - theta_E) d`).
    pub fn direction(&self, d: &Vector2<f64>) -> Vector2<f64> {
        self.rot * d
    }
}

/// Contact `i` of object `k` in its jaw's frame with its derivatives.
#[derive(Debug, Clone, Copy)]
pub struct ContactPoint {
    /// The object index `k`.
    pub object: usize,
    /// The contact index `i` within the object.
    pub contact: usize,
    /// The jaw index `j`.
    pub jaw: usize,
    /// `p_i^{E_j}[k]`.
    pub p: Point2<f64>,
    /// Its derivative with respect to `(x_E[k], y_E[k], theta_E[k], gamma[k])`.
    pub d_pose: Velocity,
    /// Its derivative with respect to `t_i[k]`.
    pub d_t: Vector2<f64>,
}

/// Every contact point in its jaw's frame at `x`, in object order then contact order.
pub fn contact_points(
    problem: &GraspProblem,
    layout: &VariableLayout,
    x: &[f64],
    out: &mut Vec<ContactPoint>,
) {
    out.clear();
    for (k, o) in problem.objects.iter().enumerate() {
        let cfg = &x[layout.pose(k)..layout.pose(k) + POSE_VARS];
        let maps = [
            JawMap::new(&o.pose, cfg, 1.0),
            JawMap::new(&o.pose, cfg, -1.0),
        ];
        for (i, c) in o.object.contacts.iter().enumerate() {
            let t = x[layout.t(k, i)];
            let j = c.jaw.index();
            let (a, b) = o.object.edge_points(c.edge);
            let (p, d_pose) = maps[j].map(&o.object.contact_point(c.edge, t));
            out.push(ContactPoint {
                object: k,
                contact: i,
                jaw: j,
                p,
                d_pose,
                d_t: maps[j].direction(&(b - a)),
            });
        }
    }
}
