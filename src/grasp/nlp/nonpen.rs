//! The non-penetration constraints (3.3)/(3.4b) for every contact `p_i^{E_j}[k]`.
//!
//! Eq. (3.3) measures against the union of *all* swept objects, the contact's own included.
//! But a contact always lies on its own object's boundary, so with its own object in the union
//! the constraint is identically zero, with a zero gradient, wherever the contact is visible
//! from the jaw: every constraint is active and degenerate at every iterate. Measured with
//! Ipopt, this pins the slacks at the bound, the barrier multipliers grow like `mu / 1e-8`,
//! and as soon as another object's sweep touches a contact the dual infeasibility jumps to
//! `1e11` and the runs do not converge. So the constraint is split into two non-degenerate
//! parts that together say the same for convex objects:
//! - `phi_j^{(k)}(p) >= 0`, the exact signed distance to the union of the *other* objects'
//!   sweeps (the composite's owner exclusion, as Eq. (2.3c) does in Chapter 2; the composite
//!   handles disjoint unions exactly, the complication Sec. 3.3 warns of);
//! - visibility of the contact's own edge from its jaw: the inward normal in the jaw frame has
//!   a non-negative component along the closing direction, `s_j (R(theta_O - theta_E) n_i)_x
//!   >= 0` (a back-facing edge lies inside its own sweep).
//!
//! For a non-convex object an edge can face the jaw and still be hidden by another part of the
//! same object; that case is not constrained here (the jaw verification re-checks the exact
//! Eq. (3.3) at the solution, and `max_violation` reports it).
//!
//! Each swept object is one composite member with the identity pose whose vertices are the
//! exact outline of [`super::swept`]; the composite is rebuilt per evaluation (the outline is
//! not a rigid motion of a fixed polygon: the sweep direction is fixed in the jaw frame while
//! the object turns). Derivative of one constraint: `dphi = grad_p . dp + sum_members
//! (d phi / d translation of the member) . v(c)`, with `v(c)` the material velocity of the
//! member's closest point (interpolated between its edge's vertex velocities); at a crossing of
//! two members' edges, both members contribute ([`SdfQuery::pose_gradients`]).

use std::sync::Arc;

use nalgebra::{Point2, Vector2};

use super::points::{ContactPoint, JawMap, VariableLayout, POSE_VARS};
use super::swept::{swept_outline, SweptError, SweptOutline, Velocity};
use crate::geometry::composite::{Composite, Feature, Member};
use crate::geometry::{Polygon, Pose};
use crate::grasp::problem::GraspProblem;

/// The swept objects in both jaw frames at one variable vector.
pub struct SweptScene {
    /// `outlines[j][k]`: object `k` swept in jaw `j`'s frame.
    pub outlines: [Vec<SweptOutline>; 2],
    /// The composites `U_k Psi~^{E_j}[k]`, one per jaw (member `k` is object `k`).
    pub composites: [Composite; 2],
}

impl SweptScene {
    /// Builds the swept objects of every object in both jaw frames.
    ///
    /// # Errors
    /// [`SweptError`] when an outline cannot be formed.
    pub fn build(
        problem: &GraspProblem,
        layout: &VariableLayout,
        x: &[f64],
        sweep_length: f64,
    ) -> Result<Self, SweptError> {
        let mut outlines: [Vec<SweptOutline>; 2] = [Vec::new(), Vec::new()];
        let mut verts = Vec::new();
        let mut vels: Vec<Velocity> = Vec::new();
        for (j, sign) in [(0usize, 1.0), (1, -1.0)] {
            for (k, o) in problem.objects.iter().enumerate() {
                let cfg = &x[layout.pose(k)..layout.pose(k) + POSE_VARS];
                let map = JawMap::new(&o.pose, cfg, sign);
                verts.clear();
                vels.clear();
                for v in o.object.polygon.vertices() {
                    let (p, d) = map.map(v);
                    verts.push(p);
                    vels.push(d);
                }
                outlines[j].push(swept_outline(&verts, &vels, sign, sweep_length)?);
            }
        }
        let composite = |list: &[SweptOutline]| {
            Composite::new(
                list.iter()
                    .enumerate()
                    .map(|(k, s)| Member {
                        polygon: Arc::new(s.polygon.clone()),
                        pose: Pose::identity(),
                        owner: k,
                    })
                    .collect(),
            )
        };
        let composites = [composite(&outlines[0]), composite(&outlines[1])];
        Ok(Self {
            outlines,
            composites,
        })
    }

    /// The signed distance of contact `c` to its jaw's composite, and its gradient: `row` gets
    /// `d phi / d (x_E, y_E, theta_E, gamma)` of every object (4 per object, object order) and
    /// then `d phi / d t_i` (length `4 K + 1`).
    pub fn distance(&self, c: &ContactPoint, row: &mut [f64]) -> f64 {
        row.fill(0.0);
        let comp = &self.composites[c.jaw];
        // The union over the other objects (the contact's own object excluded, as in Eq.
        // (2.3c)); see the module docs for why, and for the own-edge visibility constraint.
        let q = comp.signed_distance(&c.p, Some(c.object));
        if !q.is_finite() {
            // A single object: nothing else to penetrate; a constant, positive value.
            return 1.0;
        }
        let outline = &self.outlines[c.jaw][q.member];
        // At distances at the rounding level (a contact on its own object's edge, the usual
        // active case) the direction (p - closest) / distance is noise: use the closest edge's
        // outward normal, the gradient of the distance to that edge's line.
        let near = q.distance.abs() <= 1e-10 * (1.0 + c.p.coords.norm());
        let g = if near {
            let e = match q.feature {
                Feature::Edge(e) => e,
                Feature::Vertex(v) => (v + outline.polygon.len() - 1) % outline.polygon.len(),
            };
            let (a, b) = outline.polygon.edge(e);
            Vector2::new(b.y - a.y, a.x - b.x).normalize()
        } else {
            q.gradient_point()
        };
        let own = POSE_VARS * c.object;
        for col in 0..POSE_VARS {
            row[own + col] += g.x * c.d_pose[(0, col)] + g.y * c.d_pose[(1, col)];
        }
        let last = row.len() - 1;
        row[last] = g.dot(&c.d_t);
        let feature_velocity = |member: usize, edge: Option<usize>, local: &Point2<f64>| {
            let outline = &self.outlines[c.jaw][member];
            match edge {
                None => outline.velocity[vertex_of(&q.feature)],
                Some(e) => edge_velocity(&outline.polygon, &outline.velocity, e, local),
            }
        };
        let edge = match q.feature {
            Feature::Edge(e) => Some(e),
            Feature::Vertex(_) => None,
        };
        match q.crossing {
            None => {
                // d phi = g . (dp - dc), c the member's closest material point.
                let v = feature_velocity(q.member, edge, &q.closest_local);
                add_member(row, q.member, [-g.x, -g.y, 0.0], &v);
            }
            Some(cr) => {
                // A corner of the union where two members' edges cross: both move it.
                let [first, second] = q.pose_gradients(comp);
                if let Some((m, pg)) = first {
                    let v = feature_velocity(m, edge, &q.closest_local);
                    add_member(row, m, pg, &v);
                }
                if let Some((m, pg)) = second {
                    let v = feature_velocity(m, Some(cr.edge), &cr.closest_local);
                    add_member(row, m, pg, &v);
                }
            }
        }
        q.distance
    }
}

impl SweptScene {
    /// The signed distance of `c` to the union of *all* swept objects in its jaw frame, Eq.
    /// (3.3) exactly (for reporting; values within rounding of zero count as zero).
    pub fn exact_distance(&self, c: &ContactPoint) -> f64 {
        let d = self.composites[c.jaw].signed_distance(&c.p, None).distance;
        if d.abs() <= 1e-10 * (1.0 + c.p.coords.norm()) {
            0.0
        } else {
            d
        }
    }
}

fn vertex_of(f: &Feature) -> usize {
    match f {
        Feature::Vertex(v) => *v,
        Feature::Edge(e) => *e,
    }
}

/// The material velocity at `local` on edge `e` of `polygon`.
fn edge_velocity(polygon: &Polygon, vel: &[Velocity], e: usize, local: &Point2<f64>) -> Velocity {
    let n = polygon.len();
    let (a, b) = polygon.edge(e);
    let d = b - a;
    let tau = ((local - a).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
    vel[e] * (1.0 - tau) + vel[(e + 1) % n] * tau
}

/// `row[member's pose columns] += (d phi / d translation) . v`.
fn add_member(row: &mut [f64], member: usize, pose_grad: [f64; 3], v: &Velocity) {
    let o = POSE_VARS * member;
    for col in 0..POSE_VARS {
        row[o + col] += pose_grad[0] * v[(0, col)] + pose_grad[1] * v[(1, col)];
    }
}
