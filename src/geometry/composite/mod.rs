//! Composite shapes and their exact signed distance (thesis Sec. 2.3, Eq. (2.2); Sec. 3.3,
//! Eq. (3.3)).
//!
//! A [`Composite`] is a set of [`Member`]s: one shared polygon posed many times (the object at
//! every time step seen from the effector), each tagged with an `owner` (the step or object it
//! belongs to). [`Composite::signed_distance`] measures a point against the union of all members
//! whose owner is not the excluded one: the thesis's `phi[k]`, the SDF of `U_{j != k} Psi^E[j]`.
//!
//! How it is computed, exactly and without a polygon union per query or per `k`:
//! - *Outside* every non-excluded member, the distance to the union is the minimum of the
//!   distances to the members, i.e. to their edges: one nearest-edge search in a hierarchy over
//!   all edges, skipping the excluded owner's edges.
//! - *Inside*, the distance is to the union's own boundary. That boundary is built lazily, once
//!   per composite state (first inside query after a pose change), as member edges split at
//!   crossings and tagged by which owner covers them (see `boundary`), so the same build serves
//!   every excluded owner; a nearest search over the active pieces answers the query.
//!
//! Sign convention: negative inside the union, positive outside, zero on the boundary.
//! Derivatives: see [`SdfQuery`].

mod boundary;
mod frame;

use crate::geometry::{Polygon, Pose};
use boundary::{Boundary, NO_EDGE};
use frame::Frame;
use nalgebra::{Point2, Vector2};
use std::sync::{Arc, OnceLock};

/// One posed polygon of a composite.
#[derive(Clone, Debug)]
pub struct Member {
    /// The polygon in its own frame (shared between the members that are copies of one shape).
    pub polygon: Arc<Polygon>,
    /// The polygon's pose in the composite's frame.
    pub pose: Pose,
    /// Who the member belongs to (a time step or object index); queries can leave one owner out.
    pub owner: usize,
}

/// The closest boundary feature of a member's polygon (indices in the stored counter-clockwise
/// order of [`Polygon::vertices`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Feature {
    /// The interior of edge `e` (from vertex `e` to vertex `e + 1`).
    Edge(usize),
    /// Vertex `v`.
    Vertex(usize),
}

/// A second member involved in the closest point: the closest point of the union's boundary is
/// where an edge of [`SdfQuery::member`] crosses edge `edge` of this member (a corner of the
/// union that no single member has; only inside queries can land there). The distance then
/// depends on both members' poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// Index of the crossing member in the composite.
    pub member: usize,
    /// Its owner tag.
    pub owner: usize,
    /// The crossing edge of its polygon.
    pub edge: usize,
    /// The crossing point in that member's own frame.
    pub closest_local: Point2<f64>,
    /// `w_B n_B`: the part of the point gradient carried by this edge's normal (see
    /// [`SdfQuery::pose_gradients`]).
    coef: Vector2<f64>,
}

/// The result of one signed-distance query.
///
/// Derivatives. Away from ridges (points with two or more closest boundary points, Appendix A)
/// the distance is differentiable:
/// - with respect to the query point, [`SdfQuery::gradient_point`], a unit vector pointing away
///   from the union (towards increasing distance);
/// - with respect to the pose `(x, y, theta)` of the member owning the closest feature,
///   [`SdfQuery::gradient_member_pose`]; at a [`Crossing`] also of the crossing member
///   ([`SdfQuery::pose_gradients`] gives both). No other member's pose affects the distance
///   locally.
///
/// On ridges the returned derivatives are those of one of the closest features (a one-sided
/// derivative); on the boundary itself (distance exactly 0) the gradient is taken as the
/// outward normal of the closest edge (of the closest vertex's preceding edge).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SdfQuery {
    /// Signed distance: `< 0` inside the union, `> 0` outside, `|distance|` the distance to the
    /// union's boundary. `+inf` when every member is excluded (then the other fields are
    /// meaningless: `member == usize::MAX`, gradients zero).
    pub distance: f64,
    /// Index (in the composite) of the member owning the closest boundary feature.
    pub member: usize,
    /// That member's owner tag.
    pub owner: usize,
    /// The closest feature of that member's polygon.
    pub feature: Feature,
    /// The closest boundary point in that member's own frame.
    pub closest_local: Point2<f64>,
    /// The closest boundary point in the composite frame.
    pub closest: Point2<f64>,
    /// When the closest point is a crossing of two members' edges, the other member.
    pub crossing: Option<Crossing>,
    gradient: Vector2<f64>,
    /// `w_A n_A`: the covector whose pairing with the member point's velocity gives the
    /// distance's change (equal to the point gradient except at crossings).
    coef: Vector2<f64>,
}

impl SdfQuery {
    fn empty() -> Self {
        Self {
            distance: f64::INFINITY,
            member: usize::MAX,
            owner: usize::MAX,
            feature: Feature::Vertex(0),
            closest_local: Point2::origin(),
            closest: Point2::origin(),
            crossing: None,
            gradient: Vector2::zeros(),
            coef: Vector2::zeros(),
        }
    }

    /// True unless every member was excluded.
    pub fn is_finite(&self) -> bool {
        self.distance.is_finite()
    }

    /// `d distance / d p` (composite frame): unit, pointing away from the union. Undefined on
    /// ridges (a one-sided value is returned) and on the boundary (the edge normal is returned).
    pub fn gradient_point(&self) -> Vector2<f64> {
        self.gradient
    }

    /// `d distance / d (x, y, theta)` of the pose of [`SdfQuery::member`], from
    /// `-c^T (d closest / d pose)` with the closest point held fixed in the member's frame and
    /// `c` the point gradient (at a crossing, its component along this member's edge normal).
    pub fn gradient_member_pose(&self, composite: &Composite) -> [f64; 3] {
        if !self.is_finite() {
            return [0.0; 3];
        }
        pose_gradient(composite, self.member, &self.closest_local, &self.coef)
    }

    /// Every pose that the distance depends on locally, as `(member index, d distance /
    /// d (x, y, theta))`: the owning member and, at a crossing, the crossing member.
    ///
    /// At a crossing `x` of edge lines `n_A . x = a`, `n_B . x = b`, write the point gradient
    /// `g = w_A n_A + w_B n_B`; moving member `A`'s pose moves its line by `n_A . v_A` (the
    /// velocity of the material point at `x`), so `d distance = -w_A n_A . v_A - w_B n_B . v_B`.
    pub fn pose_gradients(&self, composite: &Composite) -> [Option<(usize, [f64; 3])>; 2] {
        if !self.is_finite() {
            return [None, None];
        }
        let first = Some((self.member, self.gradient_member_pose(composite)));
        let second = self.crossing.map(|c| {
            (
                c.member,
                pose_gradient(composite, c.member, &c.closest_local, &c.coef),
            )
        });
        [first, second]
    }
}

fn pose_gradient(
    c: &Composite,
    member: usize,
    local: &Point2<f64>,
    coef: &Vector2<f64>,
) -> [f64; 3] {
    let j = c.members[member].pose.transform_point_jacobian(local);
    let g = -(coef.transpose() * j);
    [g[0], g[1], g[2]]
}

/// A set of posed, owner-tagged polygons and the lazily built data for exact signed-distance
/// queries against the union of all members or of all members but one owner's.
///
/// Queries take `&self`; world-frame data and the union boundary are built on first use and
/// kept until a pose changes (the type is `Send + Sync`; builds are race-free via `OnceLock`).
pub struct Composite {
    members: Vec<Member>,
    frame: OnceLock<Frame>,
    boundary: OnceLock<Boundary>,
}

impl Clone for Composite {
    fn clone(&self) -> Self {
        Self::new(self.members.clone())
    }
}

impl std::fmt::Debug for Composite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Composite")
            .field("members", &self.members.len())
            .field("frame", &self.frame.get())
            .field("boundary", &self.boundary.get())
            .finish()
    }
}

impl std::fmt::Debug for Frame {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Frame({} edges)", self.edges.len())
    }
}

impl std::fmt::Debug for Boundary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Boundary({} pieces)", self.pieces.len())
    }
}

impl Composite {
    /// A composite of `members` (no data is built until the first query).
    pub fn new(members: Vec<Member>) -> Self {
        Self {
            members,
            frame: OnceLock::new(),
            boundary: OnceLock::new(),
        }
    }

    /// The members, in index order.
    pub fn members(&self) -> &[Member] {
        &self.members
    }

    /// Member `i`.
    pub fn member(&self, i: usize) -> &Member {
        &self.members[i]
    }

    /// The number of members.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// True without members.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Sets member `i`'s pose; cheap: drops the cached world data and union boundary, which
    /// the next query rebuilds.
    pub fn set_member_pose(&mut self, i: usize, pose: Pose) {
        self.members[i].pose = pose;
        self.invalidate();
    }

    /// Sets every member's pose from an iterator (in member order); extra items are ignored.
    pub fn set_poses(&mut self, poses: impl IntoIterator<Item = Pose>) {
        for (m, p) in self.members.iter_mut().zip(poses) {
            m.pose = p;
        }
        self.invalidate();
    }

    fn invalidate(&mut self) {
        self.frame = OnceLock::new();
        self.boundary = OnceLock::new();
    }

    fn frame(&self) -> &Frame {
        self.frame.get_or_init(|| Frame::build(&self.members))
    }

    fn boundary(&self) -> &Boundary {
        self.boundary.get_or_init(|| Boundary::build(self.frame()))
    }

    /// True when `p` (composite frame) is inside some member whose owner is not `exclude`.
    pub fn contains(&self, p: &Point2<f64>, exclude: Option<usize>) -> bool {
        self.frame().contains(p, exclude)
    }

    /// The exact signed distance from `p` (composite frame) to the union of every member whose
    /// owner is not `exclude` (`None`: all members), with the closest feature and what is needed
    /// for derivatives (see [`SdfQuery`]).
    ///
    /// ```
    /// use effopt::geometry::composite::{Composite, Feature, Member};
    /// use effopt::geometry::{Polygon, Pose};
    /// use nalgebra::Point2;
    /// use std::sync::Arc;
    /// let square = Arc::new(Polygon::new(vec![
    ///     Point2::new(0.0, 0.0), Point2::new(2.0, 0.0), Point2::new(2.0, 2.0), Point2::new(0.0, 2.0),
    /// ]).unwrap());
    /// let c = Composite::new(vec![
    ///     Member { polygon: square.clone(), pose: Pose::identity(), owner: 0 },
    ///     Member { polygon: square, pose: Pose::new(1.0, 0.0, 0.0), owner: 1 },
    /// ]);
    /// // Inside the union [0, 3] x [0, 2]: 0.5 below the top edge.
    /// let q = c.signed_distance(&Point2::new(1.5, 1.5), None);
    /// assert!((q.distance + 0.5).abs() < 1e-12);
    /// // Leaving out owner 1, the same point is inside the first square only.
    /// let q = c.signed_distance(&Point2::new(1.5, 1.5), Some(1));
    /// assert!((q.distance + 0.5).abs() < 1e-12);
    /// assert_eq!((q.member, q.owner), (0, 0));
    /// // Outside: distance to the nearest member, here the right edge of the second square.
    /// let q = c.signed_distance(&Point2::new(4.0, 1.0), None);
    /// assert!((q.distance - 1.0).abs() < 1e-12);
    /// assert_eq!((q.member, q.feature), (1, Feature::Edge(1)));
    /// // Moving that member right brings it nearer; turning it about its origin (1, 0) moves the
    /// // closest point (3, 1) left, away from p.
    /// assert_eq!(q.gradient_member_pose(&c), [-1.0, 0.0, 1.0]);
    /// ```
    pub fn signed_distance(&self, p: &Point2<f64>, exclude: Option<usize>) -> SdfQuery {
        let frame = self.frame();
        if frame.contains(p, exclude) {
            self.inside_query(frame, p, exclude)
        } else {
            self.outside_query(frame, p, exclude)
        }
    }

    fn outside_query(&self, frame: &Frame, p: &Point2<f64>, exclude: Option<usize>) -> SdfQuery {
        let Some((d2, g, t)) = frame.nearest_edge(p, exclude) else {
            return SdfQuery::empty();
        };
        let e = &frame.edges[g];
        self.finish(
            p,
            1.0,
            d2.sqrt(),
            e.member as usize,
            e.local as usize,
            t,
            NO_EDGE,
        )
    }

    fn inside_query(&self, frame: &Frame, p: &Point2<f64>, exclude: Option<usize>) -> SdfQuery {
        let boundary = self.boundary();
        let Some((d2, i, s)) = boundary.nearest(p, exclude) else {
            // Inside a member, yet no boundary: only possible for degenerate (coincident-edge)
            // input; report the deepest value we can justify, the member-edge distance.
            let mut q = self.outside_query(frame, p, exclude);
            q.distance = -q.distance;
            return q;
        };
        let pc = &boundary.pieces[i];
        let e = &frame.edges[pc.edge as usize];
        let t = pc.t0 + s * (pc.t1 - pc.t0);
        let cross = if s <= 0.0 {
            pc.start_cross
        } else if s >= 1.0 {
            pc.end_cross
        } else {
            NO_EDGE
        };
        self.finish(
            p,
            -1.0,
            d2.sqrt(),
            e.member as usize,
            e.local as usize,
            t,
            cross,
        )
    }

    /// Assembles the query from the closest point on edge `local` of `member` at parameter `t`,
    /// possibly at a crossing with global edge `cross`.
    #[allow(clippy::too_many_arguments)]
    fn finish(
        &self,
        p: &Point2<f64>,
        sign: f64,
        dist: f64,
        member: usize,
        local: usize,
        t: f64,
        cross: u32,
    ) -> SdfQuery {
        let frame = self.frame();
        let m = &self.members[member];
        let n = m.polygon.len();
        let (la, lb) = m.polygon.edge(local);
        let (feature, closest_local) = if cross == NO_EDGE && t <= 0.0 {
            (Feature::Vertex(local), la)
        } else if cross == NO_EDGE && t >= 1.0 {
            (Feature::Vertex((local + 1) % n), lb)
        } else {
            (Feature::Edge(local), la + (lb - la) * t)
        };
        let closest = m.pose.transform_point(&closest_local);
        let edge_normal = |mm: &Member, e: usize| {
            let (a, b) = mm.polygon.edge(e);
            mm.pose
                .transform_vector(&Vector2::new(b.y - a.y, a.x - b.x))
                .normalize()
        };
        let gradient = if dist > 0.0 {
            (p - closest) * (sign / dist)
        } else {
            edge_normal(m, local)
        };
        let mut coef = gradient;
        let mut crossing = None;
        if cross != NO_EDGE {
            let oe = &frame.edges[cross as usize];
            let om = &self.members[oe.member as usize];
            let (na, nb) = (edge_normal(m, local), edge_normal(om, oe.local as usize));
            let det = na.x * nb.y - na.y * nb.x;
            if det != 0.0 {
                let wa = (gradient.x * nb.y - gradient.y * nb.x) / det;
                let wb = (na.x * gradient.y - na.y * gradient.x) / det;
                coef = na * wa;
                crossing = Some(Crossing {
                    member: oe.member as usize,
                    owner: om.owner,
                    edge: oe.local as usize,
                    closest_local: om.pose.inverse_transform_point(&closest),
                    coef: nb * wb,
                });
            }
        }
        SdfQuery {
            distance: sign * dist,
            member,
            owner: m.owner,
            feature,
            closest_local,
            closest,
            crossing,
            gradient,
            coef,
        }
    }
}
