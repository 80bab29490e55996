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
//!   crossings and tagged by which owner covers their outer side (see `boundary`), so the same
//!   build serves every excluded owner; a nearest search over the active pieces answers the
//!   query.
//! - *On a member's boundary* (within the touch tolerance, `1e-11` of the composite's extent)
//!   but outside every member by their inside tests, the union's boundary decides: on it the
//!   distance is ~0, elsewhere the point is on a seam where members abut, inside the union.
//!
//! Degenerate layouts (coincident members such as the effector following the object, members
//! sharing an edge line, touching vertices, rotated copies about a shared vertex) are exact:
//! a point on a shared edge has `phi = 0` (reported `+0`), points just inside have their depth.
//! The rules are in docs/geometry.md ("Degenerate unions").
//!
//! Sign convention: negative inside the union, positive outside, zero on the boundary.
//! Derivatives: see [`SdfQuery`].
//!
//! Optional smoothing ([`SdfSettings`], [`Composite::with_settings`]; off by default): a
//! compact-support soft minimum over the boundary features near the query point, C1 across the
//! ridges of Appendix A with the sign and zero set kept exact, or a rounding offset. The math,
//! its bounds and limits are in the `smooth` module's docs (and docs/geometry.md).

mod boundary;
mod frame;
mod merge;
mod query;
mod smooth;

use crate::geometry::{Polygon, Pose};
use boundary::{Boundary, NO_EDGE};
use frame::Frame;
pub use merge::{merge_coinciding, MERGED_OWNER, MERGE_REL};
use nalgebra::{Point2, Vector2};
pub use query::{Crossing, Feature, SdfQuery};
use smooth::Blend;
pub use smooth::{SdfSettings, Smoothing, MAX_BLEND_FEATURES};
use std::sync::{Arc, OnceLock};

/// Relative distance (times the coordinates' magnitude) below which a query point counts as on
/// the boundary, so that its gradient is the feature's outward normal.
const BOUNDARY_TOL: f64 = 1e-12;
/// Offsets to the closest point below this are normalized through `hypot` (see `finish`).
const TINY_OFFSET: f64 = 1e-150;

/// `|det|` of two unit edge normals below which a crossing is treated as no crossing.
const PARALLEL_DET: f64 = 1e-9;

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

/// A set of posed, owner-tagged polygons and the lazily built data for exact signed-distance
/// queries against the union of all members or of all members but one owner's.
///
/// Queries take `&self`; world-frame data and the union boundary are built on first use and
/// kept until a pose changes (the type is `Send + Sync`; builds are race-free via `OnceLock`).
pub struct Composite {
    members: Vec<Member>,
    settings: SdfSettings,
    frame: OnceLock<Frame>,
    boundary: OnceLock<Boundary>,
}

impl Clone for Composite {
    fn clone(&self) -> Self {
        Self::with_settings(self.members.clone(), self.settings)
    }
}

impl std::fmt::Debug for Composite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Composite")
            .field("members", &self.members.len())
            .field("settings", &self.settings)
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
    /// A composite of `members` with the default settings: the exact signed distance (no data
    /// is built until the first query).
    pub fn new(members: Vec<Member>) -> Self {
        Self::with_settings(members, SdfSettings::default())
    }

    /// A composite of `members` whose queries use `settings` (e.g. smoothing).
    pub fn with_settings(members: Vec<Member>, settings: SdfSettings) -> Self {
        Self {
            members,
            settings,
            frame: OnceLock::new(),
            boundary: OnceLock::new(),
        }
    }

    /// The query settings.
    pub fn settings(&self) -> SdfSettings {
        self.settings
    }

    /// Changes the query settings (cheap: the cached geometry does not depend on them).
    pub fn set_settings(&mut self, settings: SdfSettings) {
        self.settings = settings;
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

    /// True when `p` (composite frame) is inside some member whose owner is not `exclude`, by
    /// each member's crossing-number test: a point on a member's boundary may go either way
    /// (on a seam where members abut it can be `false` although the point is inside the union;
    /// [`Composite::signed_distance`] classifies such points exactly).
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
    ///
    /// With [`SdfSettings::smoothing`] set, the smoothed value and its derivatives (see
    /// [`SdfQuery`]); the default gives the exact SDF.
    pub fn signed_distance(&self, p: &Point2<f64>, exclude: Option<usize>) -> SdfQuery {
        let frame = self.frame();
        let mut inside = frame.contains(p, exclude);
        let q = if inside {
            self.inside_query(frame, p, exclude)
        } else {
            let q = self.outside_query(frame, p, exclude);
            if q.distance <= frame.tol {
                // On a member's boundary: on the union's boundary, or on a seam where members
                // abut (inside the union, which the crossing-number test of each member alone
                // cannot tell). The union's boundary decides.
                let qi = self.inside_query(frame, p, exclude);
                if -qi.distance > frame.tol {
                    inside = true;
                    qi
                } else {
                    q
                }
            } else {
                q
            }
        };
        match self.settings.smoothing {
            Smoothing::None => q,
            Smoothing::Rounded { radius } => smooth::rounded(q, radius),
            Smoothing::SoftMin { radius } => {
                self.soft_min_query(frame, p, exclude, inside, q, radius)
            }
        }
    }

    /// [`Composite::signed_distance`], polling `stop` while the union's boundary is built when
    /// the query needs it (a point inside a member or within the touch tolerance of one: where
    /// many members overlap without coinciding, that build can take minutes); `None` when
    /// `stop` returned true first (nothing is kept of the unfinished build). Points clear of
    /// every member need only the members' edges and never build the boundary.
    pub fn signed_distance_until(
        &self,
        p: &Point2<f64>,
        exclude: Option<usize>,
        stop: &mut dyn FnMut() -> bool,
    ) -> Option<SdfQuery> {
        if self.boundary.get().is_none() && self.needs_boundary(p, exclude) {
            let built = Boundary::build_until(self.frame(), stop)?;
            let _ = self.boundary.set(built);
        }
        Some(self.signed_distance(p, exclude))
    }

    /// Whether [`Composite::signed_distance`] at `p` may reach the union's boundary: with
    /// smoothing always, else inside a member or within the touch tolerance of one (its
    /// tests, in the same order).
    fn needs_boundary(&self, p: &Point2<f64>, exclude: Option<usize>) -> bool {
        let frame = self.frame();
        self.settings.smoothing != Smoothing::None
            || frame.contains(p, exclude)
            || self.outside_query(frame, p, exclude).distance <= frame.tol
    }

    fn outside_query(&self, frame: &Frame, p: &Point2<f64>, exclude: Option<usize>) -> SdfQuery {
        let Some((d2, g, t)) = frame.nearest_edge(p, exclude) else {
            return SdfQuery::empty();
        };
        self.edge_feature(frame, p, d2, g, t)
    }

    /// The exact query data of member edge `g` (global index) at squared distance `d2` and
    /// parameter `t`, for an outside point.
    fn edge_feature(&self, frame: &Frame, p: &Point2<f64>, d2: f64, g: usize, t: f64) -> SdfQuery {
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
            // Inside a member by its crossing-number test, yet no active boundary piece (every
            // piece left out, or rounding at a member's boundary): report the member-edge
            // distance, the deepest value we can justify.
            let mut q = self.outside_query(frame, p, exclude);
            q.distance = -q.distance;
            q.exact = q.distance;
            return q;
        };
        self.piece_feature(frame, boundary, p, d2, i, s)
    }

    /// The exact query data of union boundary piece `i` at squared distance `d2` and parameter
    /// `s` along it, for an inside point.
    fn piece_feature(
        &self,
        frame: &Frame,
        boundary: &Boundary,
        p: &Point2<f64>,
        d2: f64,
        i: usize,
        s: f64,
    ) -> SdfQuery {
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
        // Within rounding of the boundary `p - closest` is rounding noise (and `dist` too):
        // use the feature's outward normal (at a vertex, the mean of its two edges' normals).
        // Elsewhere normalize `p - closest` by its own length, so the gradient is unit even
        // when `dist` (from the search) and `closest` (mapped from the member frame) differ in
        // the last bits.
        let off = p - closest;
        let r = off.norm();
        // The rounding of `closest` scales with both frames' coordinates.
        let scale = p
            .coords
            .amax()
            .max(closest.coords.amax())
            .max(closest_local.coords.amax());
        let gradient = if r > BOUNDARY_TOL * scale {
            if r >= TINY_OFFSET {
                off * (sign / r)
            } else {
                // Below about 1e-154 the squares underflow to subnormals and `norm` loses
                // digits (fuzz finding 11: a 4.5e-160 offset gave a gradient of length
                // 0.9999975): measure with `hypot` and divide component-wise, as `1 / r`
                // overflows for a subnormal `r` (finding 12). Only here, so that ordinary
                // queries keep their bits.
                let r = off.x.hypot(off.y);
                Vector2::new(off.x / r, off.y / r) * sign
            }
        } else {
            match feature {
                Feature::Edge(e) => edge_normal(m, e),
                Feature::Vertex(v) => {
                    let s = edge_normal(m, (v + n - 1) % n) + edge_normal(m, v);
                    if s.norm() > 1e-6 {
                        s.normalize()
                    } else {
                        edge_normal(m, local)
                    }
                }
            }
        };
        let mut coef = gradient;
        let mut crossing = None;
        if cross != NO_EDGE {
            let oe = &frame.edges[cross as usize];
            let om = &self.members[oe.member as usize];
            let (na, nb) = (edge_normal(m, local), edge_normal(om, oe.local as usize));
            let det = na.x * nb.y - na.y * nb.x;
            // Nearly parallel edges (the normals are unit): no well-defined corner; keep the
            // one-sided derivative of this member's edge, as on ridges.
            if det.abs() > PARALLEL_DET {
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
        // Zero on the boundary is +0 from either side.
        let distance = if dist == 0.0 { 0.0 } else { sign * dist };
        SdfQuery {
            distance,
            member,
            owner: m.owner,
            feature,
            closest_local,
            closest,
            crossing,
            gradient,
            coef,
            exact: distance,
            blend: Blend::EMPTY,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polygon;

    /// `n + 1` unit squares shifted along x by `1 / n` each: they overlap without coinciding,
    /// and their top and bottom edges are collinear (an object sliding along its own edge).
    fn sliding_squares(n: usize) -> Composite {
        let square = Arc::new(
            Polygon::new(vec![
                Point2::new(0.0, 0.0),
                Point2::new(1.0, 0.0),
                Point2::new(1.0, 1.0),
                Point2::new(0.0, 1.0),
            ])
            .unwrap(),
        );
        Composite::new(
            (0..=n)
                .map(|j| Member {
                    polygon: square.clone(),
                    pose: Pose::new(j as f64 / n as f64, 0.0, 0.0),
                    owner: j,
                })
                .collect(),
        )
    }

    #[test]
    fn a_stop_polled_while_the_boundary_is_built_ends_the_query() {
        // On the shared top edge: the union's boundary decides, and its build polls per edge.
        let on_edge = Point2::new(1.2, 1.0);
        let mut polls = 0usize;
        let stopped = sliding_squares(40).signed_distance_until(&on_edge, Some(3), &mut || {
            polls += 1;
            polls > 10
        });
        assert!(stopped.is_none());
        assert_eq!(polls, 11);
        // Never stopped: the same value as the unpolled query, one poll per member edge.
        let c = sliding_squares(40);
        let mut polls = 0usize;
        let q = c
            .signed_distance_until(&on_edge, Some(3), &mut || {
                polls += 1;
                false
            })
            .unwrap();
        assert_eq!(polls, 41 * 4);
        let reference = sliding_squares(40).signed_distance(&on_edge, Some(3));
        assert_eq!(q.distance, reference.distance);
        assert!(q.distance.abs() <= 1e-12, "{}", q.distance);
        // Inside the union: negative, as unpolled.
        let inside = Point2::new(1.0, 0.5);
        let qi = c
            .signed_distance_until(&inside, None, &mut || true)
            .unwrap();
        assert_eq!(qi.distance, c.signed_distance(&inside, None).distance);
        assert!(qi.distance < -0.4, "{}", qi.distance);
        // Clear of every member the boundary is not needed: a stop does not end the query.
        let far = Point2::new(0.5, 3.0);
        let c = sliding_squares(40);
        let qf = c.signed_distance_until(&far, None, &mut || true).unwrap();
        assert!((qf.distance - 2.0).abs() <= 1e-12, "{}", qf.distance);
    }
}
