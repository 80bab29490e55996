//! The per-state world-frame data of a composite: member vertices mapped into the composite's
//! frame, their edges, and the two hierarchies (over member boxes, over edges) that the queries
//! and the boundary build share. Built once per composite state (poses), reused by every query.

use super::smooth::Window;
use super::Member;
use crate::geometry::bvh::{Aabb, Bvh};
use crate::geometry::polygon::cross;
use nalgebra::Point2;

/// One member edge in the composite frame.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WorldEdge {
    pub a: Point2<f64>,
    pub b: Point2<f64>,
    pub member: u32,
    /// Edge index in the member's polygon (counter-clockwise indexing).
    pub local: u32,
}

pub(crate) struct Frame {
    /// All members' vertices in the composite frame, member after member.
    pub world: Vec<Point2<f64>>,
    /// Member `i`'s vertices are `world[offsets[i]..offsets[i + 1]]`; its edges likewise in
    /// `edges`.
    pub offsets: Vec<usize>,
    pub edges: Vec<WorldEdge>,
    pub owners: Vec<usize>,
    pub member_bvh: Bvh,
    pub edge_bvh: Bvh,
}

/// The closest point of segment `ab` to `p`: `(squared distance, parameter t in [0, 1])`.
#[inline]
pub(crate) fn closest_on_segment(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> (f64, f64) {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = a + ab * t;
    ((p - q).norm_squared(), t)
}

/// Crossing-number inside test of `p` against the closed loop `verts` (either orientation).
/// Points exactly on the boundary may land on either side (a measure-zero set).
#[inline]
pub(crate) fn inside_loop(p: &Point2<f64>, verts: &[Point2<f64>]) -> bool {
    let n = verts.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (verts[j], verts[i]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// Intersection parameters `(t, u)` of segments `ab` and `cd` (points `a + t (b - a)` =
/// `c + u (d - c)`), when they cross or touch at one point; parallel segments give `None`.
#[inline]
pub(crate) fn segment_crossing(
    a: &Point2<f64>,
    b: &Point2<f64>,
    c: &Point2<f64>,
    d: &Point2<f64>,
) -> Option<(f64, f64)> {
    let r = b - a;
    let s = d - c;
    let den = cross(&r, &s);
    if den == 0.0 {
        return None;
    }
    let ac = c - a;
    let t = cross(&ac, &s) / den;
    let u = cross(&ac, &r) / den;
    if (0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u) {
        Some((t, u))
    } else {
        None
    }
}

impl Frame {
    pub fn build(members: &[Member]) -> Self {
        let total: usize = members.iter().map(|m| m.polygon.len()).sum();
        let mut world = Vec::with_capacity(total);
        let mut offsets = Vec::with_capacity(members.len() + 1);
        let mut edges = Vec::with_capacity(total);
        let mut member_boxes = Vec::with_capacity(members.len());
        offsets.push(0);
        for (mi, m) in members.iter().enumerate() {
            let start = world.len();
            let r = m.pose.rotation();
            let t = m.pose.translation();
            world.extend(
                m.polygon
                    .vertices()
                    .iter()
                    .map(|v| Point2::from(r * v.coords + t)),
            );
            let n = world.len() - start;
            for e in 0..n {
                edges.push(WorldEdge {
                    a: world[start + e],
                    b: world[start + (e + 1) % n],
                    member: mi as u32,
                    local: e as u32,
                });
            }
            member_boxes.push(Aabb::of_points(&world[start..]));
            offsets.push(world.len());
        }
        let edge_boxes: Vec<Aabb> = edges.iter().map(|e| Aabb::of_segment(&e.a, &e.b)).collect();
        Self {
            member_bvh: Bvh::build(&member_boxes),
            edge_bvh: Bvh::build(&edge_boxes),
            world,
            offsets,
            edges,
            owners: members.iter().map(|m| m.owner).collect(),
        }
    }

    pub fn member_vertices(&self, i: usize) -> &[Point2<f64>] {
        &self.world[self.offsets[i]..self.offsets[i + 1]]
    }

    /// True when `p` is inside some member whose owner is not `exclude`.
    pub fn contains(&self, p: &Point2<f64>, exclude: Option<usize>) -> bool {
        !self.member_bvh.for_each_containing(p, |i| {
            let i = i as usize;
            if Some(self.owners[i]) == exclude {
                return true;
            }
            !inside_loop(p, self.member_vertices(i))
        })
    }

    /// Calls `f(j)` for every member `j != skip` that contains `p`; classifies boundary pieces.
    pub fn covers(&self, p: &Point2<f64>, skip: usize, mut f: impl FnMut(usize)) {
        self.member_bvh.for_each_containing(p, |i| {
            let i = i as usize;
            if i != skip && inside_loop(p, self.member_vertices(i)) {
                f(i);
            }
            true
        });
    }

    /// The nearest edge of a member whose owner is not `exclude`:
    /// `(squared distance, edge index, parameter)`, or `None` when no member is left.
    pub fn nearest_edge(
        &self,
        p: &Point2<f64>,
        exclude: Option<usize>,
    ) -> Option<(f64, usize, f64)> {
        let mut found = None;
        self.edge_bvh.nearest(p, f64::INFINITY, |g, best| {
            let e = &self.edges[g as usize];
            if Some(self.owners[e.member as usize]) == exclude {
                return best;
            }
            let (d2, t) = closest_on_segment(p, &e.a, &e.b);
            if d2 < best {
                found = Some((d2, g as usize, t));
                d2
            } else {
                best
            }
        });
        found
    }

    /// Offers every edge of a member whose owner is not `exclude` within the window to `win`
    /// (squared distance, edge index, parameter).
    pub fn edges_within(&self, p: &Point2<f64>, exclude: Option<usize>, win: &mut Window) {
        self.edge_bvh.nearest(p, win.bound(), |g, best| {
            let e = &self.edges[g as usize];
            if Some(self.owners[e.member as usize]) == exclude {
                return best;
            }
            let (d2, t) = closest_on_segment(p, &e.a, &e.b);
            win.offer(d2, g, t)
        });
    }
}
