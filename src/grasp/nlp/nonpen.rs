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
//! - own-object occlusion, for non-convex objects whose edge can face the jaw and still be
//!   hidden by another part of the same object: the signed distance to the object's *own*
//!   sweep at a point a small offset `delta` behind the contact (towards its jaw) is `>= 0`
//!   ([`SweptScene::own_distance`]); at the contact itself it would be the degenerate zero.
//!
//! `max_violation` reports Eq. (3.3) exactly as the thesis writes it (all objects, at the
//! contact itself).
//!
//! Each swept object is one composite member with the identity pose whose vertices are the
//! exact outline of [`super::swept`]; the composite is rebuilt per evaluation (the outline is
//! not a rigid motion of a fixed polygon: the sweep direction is fixed in the jaw frame while
//! the object turns). Derivative of one constraint: `dphi = grad_p . dp + sum_members
//! (d phi / d translation of the member) . v(c)`, with `v(c)` the material velocity of the
//! member's closest point (interpolated between its edge's vertex velocities); at a crossing of
//! two members' edges, both members contribute ([`crate::geometry::composite::SdfQuery::pose_gradients`]).

use std::sync::Arc;

use nalgebra::{Point2, Vector2};

use super::points::{ContactPoint, JawMap, VariableLayout, POSE_VARS};
use super::swept::{swept_outline, SweptError, SweptOutline, Velocity};
use crate::geometry::composite::{Composite, Feature, Member, SdfQuery};
use crate::geometry::{Polygon, Pose};
use crate::grasp::problem::GraspProblem;

/// The swept objects in both jaw frames at one variable vector.
pub struct SweptScene {
    /// `outlines[j][k]`: object `k` swept in jaw `j`'s frame.
    pub outlines: [Vec<SweptOutline>; 2],
    /// The composites `U_k Psi~^{E_j}[k]`, one per jaw (member `k` is object `k`; keep-outs,
    /// when on, follow as members `K..`, see [`super::keepout`]).
    pub composites: [Composite; 2],
    /// `keepouts[j]`: for each keep-out member of jaw `j`'s composite (member `K + index`),
    /// the global index of its source contact (of the other jaw) and the grasp `k` whose
    /// opening places it.
    pub keepouts: [Vec<(usize, usize)>; 2],
    objects: usize,
}

/// The keep-out hexagons of both destination jaws (see [`super::keepout::keepout_polygon`]).
pub type KeepoutShapes = [Arc<Polygon>; 2];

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
        keepout: Option<(&KeepoutShapes, &[ContactPoint])>,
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
        let n_obj = problem.objects.len();
        let mut keepouts: [Vec<(usize, usize)>; 2] = [Vec::new(), Vec::new()];
        let mut composite = |j: usize, list: &[SweptOutline]| {
            let mut members: Vec<Member> = list
                .iter()
                .enumerate()
                .map(|(k, s)| Member {
                    polygon: Arc::new(s.polygon.clone()),
                    pose: Pose::identity(),
                    owner: k,
                })
                .collect();
            if let Some((shapes, points)) = keepout {
                let sign = if j == 0 { 1.0 } else { -1.0 };
                for (src, c) in points.iter().enumerate().filter(|(_, c)| c.jaw != j) {
                    for k in 0..n_obj {
                        let shift = sign * x[layout.gamma(k)];
                        keepouts[j].push((src, k));
                        members.push(Member {
                            polygon: shapes[j].clone(),
                            pose: Pose::new(c.p.x + shift, c.p.y, 0.0),
                            owner: n_obj + members.len(),
                        });
                    }
                }
            }
            Composite::new(members)
        };
        let composites = [composite(0, &outlines[0]), composite(1, &outlines[1])];
        Ok(Self {
            outlines,
            composites,
            keepouts,
            objects: n_obj,
        })
    }

    /// The signed distance of contact `c` to its jaw's composite, and its gradient: `row` gets
    /// `d phi / d (x_E, y_E, theta_E, gamma)` of every object (4 per object, object order) and
    /// then `d phi / d t_i` (length `4 K + 1`).
    ///
    /// With keep-outs, `row` has `M` more entries, `d phi / d t` of every contact (global
    /// contact order), and `points` must be the contact points the scene was built with.
    pub fn distance(&self, c: &ContactPoint, points: &[ContactPoint], row: &mut [f64]) -> f64 {
        row.fill(0.0);
        let comp = &self.composites[c.jaw];
        // The union over the other objects (the contact's own object excluded, as in Eq.
        // (2.3c)); see the module docs for why, and for the own-edge visibility constraint.
        let q = comp.signed_distance(&c.p, Some(c.object));
        if !q.is_finite() {
            // A single object: nothing else to penetrate; a constant, positive value.
            return 1.0;
        }
        let g = self.point_gradient(c, &q, (q.member < self.objects).then_some(q.member), row);
        let own_t = POSE_VARS * self.objects;
        // Adds (d phi / d translation of member m) . (velocity of its closest point).
        let add =
            |row: &mut [f64], m: usize, pg: [f64; 3], edge: Option<usize>, local: &Point2<f64>| {
                if m < self.objects {
                    let outline = &self.outlines[c.jaw][m];
                    let v = match edge {
                        None => outline.velocity[vertex_of(&q.feature)],
                        Some(e) => edge_velocity(&outline.polygon, &outline.velocity, e, local),
                    };
                    add_member(row, m, pg, &v);
                } else {
                    // A keep-out: translated with its source contact and by s_j gamma[k].
                    let (src, k) = self.keepouts[c.jaw][m - self.objects];
                    let s = &points[src];
                    add_member(row, s.object, pg, &s.d_pose);
                    // add_member added (s_src/2) * pg_x at gamma of the source object through
                    // d_pose; the shift adds s_j at gamma[k].
                    let sign = if c.jaw == 0 { 1.0 } else { -1.0 };
                    row[POSE_VARS * k + 3] += pg[0] * sign;
                    row[own_t + 1 + src] += pg[0] * s.d_t.x + pg[1] * s.d_t.y;
                }
            };
        let edge = match q.feature {
            Feature::Edge(e) => Some(e),
            Feature::Vertex(_) => None,
        };
        match q.crossing {
            None => {
                // d phi = g . (dp - dc), c the member's closest material point.
                add(row, q.member, [-g.x, -g.y, 0.0], edge, &q.closest_local);
            }
            Some(cr) => {
                // A corner of the union where two members' edges cross: both move it.
                let [first, second] = q.pose_gradients(comp);
                if let Some((m, pg)) = first {
                    add(row, m, pg, edge, &q.closest_local);
                }
                if let Some((m, pg)) = second {
                    add(row, m, pg, Some(cr.edge), &cr.closest_local);
                }
            }
        }
        q.distance
    }
}

impl SweptScene {
    /// Own-object occlusion (non-convex objects): the signed distance of the point `delta`
    /// behind contact `c` (towards its jaw, `p - s_j delta e_x`) to its *own* swept object,
    /// and its derivative into `row` (`d/d (x_E, y_E, theta_E, gamma)` of the contact's
    /// object, then `d/dt_i`; length 5). Positive when the contact's edge is visible from the
    /// jaw and not hidden by another part of the same object; the offset keeps the value away
    /// from the degenerate zero of Eq. (3.3) at the contact itself.
    pub fn own_distance(&self, c: &ContactPoint, delta: f64, row: &mut [f64; 5]) -> f64 {
        row.fill(0.0);
        let sign = if c.jaw == 0 { 1.0 } else { -1.0 };
        let outline = &self.outlines[c.jaw][c.object];
        let p = Point2::new(c.p.x - sign * delta, c.p.y);
        let comp = Composite::new(vec![Member {
            polygon: Arc::new(outline.polygon.clone()),
            pose: Pose::identity(),
            owner: 0,
        }]);
        let q = comp.signed_distance(&p, None);
        let g = q.gradient_point();
        let v = match q.feature {
            Feature::Vertex(i) => outline.velocity[i],
            Feature::Edge(e) => {
                edge_velocity(&outline.polygon, &outline.velocity, e, &q.closest_local)
            }
        };
        for col in 0..POSE_VARS {
            row[col] =
                g.x * (c.d_pose[(0, col)] - v[(0, col)]) + g.y * (c.d_pose[(1, col)] - v[(1, col)]);
        }
        row[4] = g.dot(&c.d_t);
        q.distance
    }

    /// The gradient `g` of a distance `q` (of contact `c`, to member `q.member` of its jaw's
    /// composite) with respect to the contact point, and its share through the contact's own
    /// pose and `t` written into `row` (`row[4 o + col]` of the contact's object `o`, and
    /// `row[4 K]`). At distances at the rounding level of zero (a contact on its own object's
    /// edge, the usual active case) the direction `(p - closest) / distance` is noise: when the
    /// closest member is an object (`object`, its index; `None` for a keep-out), the outward
    /// normal of `q`'s closest edge of that object is used, the gradient of the distance to
    /// that edge's line.
    fn point_gradient(
        &self,
        c: &ContactPoint,
        q: &SdfQuery,
        object: Option<usize>,
        row: &mut [f64],
    ) -> Vector2<f64> {
        let near = q.distance.abs() <= 1e-10 * (1.0 + c.p.coords.norm());
        let g = if let (true, Some(m)) = (near, object) {
            let outline = &self.outlines[c.jaw][m];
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
        row[POSE_VARS * self.objects] = g.dot(&c.d_t);
        g
    }

    /// The signed distance of contact `c` to the swept object `member` alone (one of the
    /// *other* objects, no keep-outs), and its gradient in `row` as [`SweptScene::distance`]
    /// (length `4 K + 1`). The union's exterior is the intersection of the members' exteriors,
    /// so `phi_j^{(k, m)} >= 0` for every other object `m` says exactly what
    /// [`SweptScene::distance`]` >= 0` says, without the union's switches between members:
    /// the distance to one convex sweep is continuously differentiable outside it.
    pub fn member_distance(&self, c: &ContactPoint, member: usize, row: &mut [f64]) -> f64 {
        row.fill(0.0);
        let outline = &self.outlines[c.jaw][member];
        let single = Composite::new(vec![Member {
            polygon: self.composites[c.jaw].member(member).polygon.clone(),
            pose: Pose::identity(),
            owner: 0,
        }]);
        let q = single.signed_distance(&c.p, None);
        if !q.is_finite() {
            return 1.0;
        }
        let g = self.point_gradient(c, &q, Some(member), row);
        // d phi = g . (dp - dc), c the member's closest material point.
        let v = match q.feature {
            Feature::Vertex(v) => outline.velocity[v],
            Feature::Edge(e) => {
                edge_velocity(&outline.polygon, &outline.velocity, e, &q.closest_local)
            }
        };
        add_member(row, member, [-g.x, -g.y, 0.0], &v);
        q.distance
    }

    /// The signed distance of `c` to the union of *all* swept objects in its jaw frame, Eq.
    /// (3.3) exactly (for reporting; values within rounding of zero count as zero).
    pub fn exact_distance(&self, c: &ContactPoint) -> f64 {
        let d = self.composites[c.jaw].signed_distance(&c.p, None).distance;
        // (keep-outs are members too: with them on, this includes jaw-jaw clearance)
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
