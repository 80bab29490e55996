//! The per-state world-frame data of a composite: member vertices mapped into the composite's
//! frame, their edges, and the two hierarchies (over member boxes, over edges) that the queries
//! and the boundary build share. Built once per composite state (poses), reused by every query.

use super::smooth::Window;
use super::Member;
use crate::geometry::bvh::{Aabb, Bvh};
use crate::geometry::polygon::cross;
use nalgebra::{Point2, Vector2};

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
    /// The touch tolerance (absolute; see [`TOUCH_REL`]).
    pub tol: f64,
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

/// Crossing-number inside test of `p` against the closed loop `verts` (either orientation):
/// [`crate::geometry::polygon::winds_around`].
#[inline]
pub(crate) fn inside_loop(p: &Point2<f64>, verts: &[Point2<f64>]) -> bool {
    crate::geometry::polygon::winds_around(verts, p)
}

/// Relative size (of the composite's extent) below which two boundary features count as
/// touching: a vertex this near an edge lies on it, edges this near one line are collinear.
/// Far above the rounding of posed coordinates (a few `1e-16`), far below the smallest polygon
/// feature (`4e-9` of its size, `Polygon::new`).
pub(crate) const TOUCH_REL: f64 = 1e-11;
/// The same for the coordinates' magnitude (the rounding of a pose far from the origin).
pub(crate) const TOUCH_ABS_REL: f64 = 1e-14;

/// How edge `o` meets edge `e` (both in the composite frame), within the touch tolerance `tol`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Meeting {
    /// Apart (farther than `tol` from each other).
    Apart,
    /// A proper crossing of both interiors at parameter `t` of `e` (no end within `tol` of the
    /// other segment).
    Crossing(f64),
    /// Touching: an end of one lies on the other (a shared or touching vertex, a vertex on an
    /// edge, collinear overlapping edges). `cuts` are the parameters along `e` of `o`'s ends
    /// that lie on `e`'s interior (`NAN` when none), and of a proper crossing if any.
    Touching { cuts: [f64; 3] },
}

/// Classifies how `o` meets `e` (see [`Meeting`]). `tol` is absolute.
#[inline]
pub(crate) fn meet(e: &WorldEdge, o: &WorldEdge, tol: f64) -> Meeting {
    let r = e.b - e.a;
    let s = o.b - o.a;
    let (lr2, ls2) = (r.norm_squared(), s.norm_squared());
    let tol2 = tol * tol;
    // `|r|` times the signed distances of `o`'s ends from `e`'s line, and `|s|` times those
    // of `e`'s ends from `o`'s line.
    let (oa, ob) = (cross(&r, &(o.a - e.a)), cross(&r, &(o.b - e.a)));
    let (ea, eb) = (cross(&s, &(e.a - o.a)), cross(&s, &(e.b - o.a)));
    let near_e = |x: f64| x * x <= tol2 * lr2;
    let near_o = |x: f64| x * x <= tol2 * ls2;
    let (te, to) = (tol / lr2.sqrt(), tol / ls2.sqrt());
    let on_e = |p: &Point2<f64>| {
        let t = (p - e.a).dot(&r) / lr2;
        (t >= -te && t <= 1.0 + te).then_some(t)
    };
    let on_o = |p: &Point2<f64>| {
        let u = (p - o.a).dot(&s) / ls2;
        u >= -to && u <= 1.0 + to
    };
    let mut cuts = [f64::NAN; 3];
    let mut touching = false;
    for (k, (x, p)) in [(oa, o.a), (ob, o.b)].into_iter().enumerate() {
        if near_e(x) {
            if let Some(t) = on_e(&p) {
                touching = true;
                if t > 0.0 && t < 1.0 {
                    cuts[k] = t;
                }
            }
        }
    }
    for (x, p) in [(ea, e.a), (eb, e.b)] {
        if near_o(x) && on_o(&p) {
            touching = true;
        }
    }
    let crosses = (oa > 0.0) != (ob > 0.0) && (ea > 0.0) != (eb > 0.0) && ea != eb;
    // The zero of `e`'s ends' distances to `o`'s line.
    let t = if crosses { ea / (ea - eb) } else { f64::NAN };
    if touching {
        if t > 0.0 && t < 1.0 {
            cuts[2] = t;
        }
        Meeting::Touching { cuts }
    } else if crosses && oa != 0.0 && ob != 0.0 && ea != 0.0 && eb != 0.0 {
        Meeting::Crossing(t)
    } else {
        Meeting::Apart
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
        let all = Aabb::of_points(&world);
        let extent = (all.hi.x - all.lo.x).max(all.hi.y - all.lo.y);
        let magnitude = all.lo.coords.amax().max(all.hi.coords.amax());
        let tol = if world.is_empty() {
            0.0
        } else {
            TOUCH_REL * extent + TOUCH_ABS_REL * magnitude
        };
        Self {
            tol,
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

    /// Calls `f(j)` for every member `j != skip` that covers the outer side of a boundary piece
    /// through `p` running along `dir` (its member on the left): strictly containing `p`, or,
    /// with `p` on its boundary (within `tol`), along an edge running the other way (the
    /// members abut there). A member whose edge runs along the piece the same way (coincident
    /// or collinear overlapping edges) lies on the same side and does not cover it.
    pub fn covers_outward(
        &self,
        p: &Point2<f64>,
        dir: &Vector2<f64>,
        skip: usize,
        mut f: impl FnMut(usize),
    ) {
        let probe = Aabb {
            lo: Point2::new(p.x - self.tol, p.y - self.tol),
            hi: Point2::new(p.x + self.tol, p.y + self.tol),
        };
        let tol2 = self.tol * self.tol;
        self.member_bvh.for_each_overlapping(&probe, |i| {
            let i = i as usize;
            if i == skip {
                return;
            }
            let verts = self.member_vertices(i);
            let mut nearest = (f64::INFINITY, 0);
            let n = verts.len();
            for k in 0..n {
                let (d2, _) = closest_on_segment(p, &verts[k], &verts[(k + 1) % n]);
                if d2 < nearest.0 {
                    nearest = (d2, k);
                }
            }
            let covers = if nearest.0 <= tol2 {
                let k = nearest.1;
                (verts[(k + 1) % n] - verts[k]).dot(dir) < 0.0
            } else {
                inside_loop(p, verts)
            };
            if covers {
                f(i);
            }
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
