//! A brute-force exact signed distance to the union of a composite's members, for degenerate
//! layouts (coincident members, collinear overlapping edges, touching vertices), written
//! without the library's distance code.
//!
//! The union's boundary is found by exact segment splitting, no sampling: every member edge is
//! cut wherever another member's edge crosses it, and wherever another member's vertex lies on
//! it (which includes the ends of collinear overlaps). A piece between two cuts is on the
//! union's boundary exactly when the union does not cover its outward side, tested by probing
//! one point a tiny step (`1e-7` of the layout's size) outward from the piece's midpoint with a
//! winding-number inside test (pieces shorter than the tolerance are skipped: they add no
//! boundary point that their neighbours lack). Extra cuts never change the answer, so the cuts
//! need no care;
//! the probe is right whenever no other edge runs within the step of the midpoint without
//! touching the piece (true for the layouts the tests generate: gaps are 0 or large).
//!
//! The signed distance is `-d` for points in the closed union (inside a member by winding
//! number, or within `1e-10` of the size of a member's boundary) and `+d` elsewhere, `d` the
//! distance to the kept pieces (so points on the union's boundary get 0 either way, and points
//! on a seam between abutting members get their depth).

use super::{winding, world_vertices};
use effopt::geometry::composite::Composite;
use nalgebra::{Point2, Vector2};

/// The exact union boundary of the members whose owner is not `exclude`.
pub struct ExactUnion {
    pub loops: Vec<Vec<Point2<f64>>>,
    pub pieces: Vec<(Point2<f64>, Point2<f64>)>,
    /// The layout's size (largest extent of its bounding box).
    pub size: f64,
    tol: f64,
}

fn cross(u: &Vector2<f64>, v: &Vector2<f64>) -> f64 {
    u.x * v.y - u.y * v.x
}

/// Distance from `p` to the segment `ab`.
pub fn segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

impl ExactUnion {
    pub fn new(c: &Composite, exclude: Option<usize>) -> Self {
        let loops: Vec<Vec<Point2<f64>>> = c
            .members()
            .iter()
            .filter(|m| Some(m.owner) != exclude)
            .map(world_vertices)
            .collect();
        let all: Vec<Point2<f64>> = c.members().iter().flat_map(world_vertices).collect();
        let (lo, hi) = super::bounds(&all);
        let size = (hi.x - lo.x).max(hi.y - lo.y).max(1e-300);
        let tol = 1e-10 * size;
        let step = 1e-7 * size;
        let mut pieces = Vec::new();
        for (li, l) in loops.iter().enumerate() {
            for e in 0..l.len() {
                let (a, b) = (l[e], l[(e + 1) % l.len()]);
                let r = b - a;
                let len = r.norm();
                let mut cuts = vec![0.0, 1.0];
                for (lj, o) in loops.iter().enumerate() {
                    if lj == li {
                        continue;
                    }
                    for f in 0..o.len() {
                        let (c0, d0) = (o[f], o[(f + 1) % o.len()]);
                        // The other edge's ends lying on this edge (touching vertices, the ends
                        // of a collinear overlap).
                        for q in [c0, d0] {
                            let t = (q - a).dot(&r) / (len * len);
                            if (cross(&r, &(q - a)) / len).abs() <= tol && t > 0.0 && t < 1.0 {
                                cuts.push(t);
                            }
                        }
                        // A proper crossing.
                        let s = d0 - c0;
                        let den = cross(&r, &s);
                        if den != 0.0 {
                            let ac = c0 - a;
                            let t = cross(&ac, &s) / den;
                            let u = cross(&ac, &r) / den;
                            if t > 0.0 && t < 1.0 && (0.0..=1.0).contains(&u) {
                                cuts.push(t);
                            }
                        }
                    }
                }
                cuts.sort_by(f64::total_cmp);
                let outward = Vector2::new(r.y, -r.x) / len;
                for w in cuts.windows(2) {
                    // A piece shorter than the tolerance (cuts a rounding apart at a shared
                    // vertex) adds no boundary point its neighbours lack, and its probe, a step
                    // from that vertex, could land exactly on another edge.
                    if (w[1] - w[0]) * len <= tol {
                        continue;
                    }
                    let (pa, pb) = (a + r * w[0], a + r * w[1]);
                    let probe = Point2::from((pa.coords + pb.coords) * 0.5) + outward * step;
                    let covered = loops.iter().any(|o| winding(&probe, o) != 0);
                    if !covered {
                        pieces.push((pa, pb));
                    }
                }
            }
        }
        Self {
            loops,
            pieces,
            size,
            tol,
        }
    }

    /// True when `p` is in the closed union (inside a member or on a member's boundary).
    pub fn in_closed_union(&self, p: &Point2<f64>) -> bool {
        self.loops.iter().any(|l| {
            winding(p, l) != 0
                || (0..l.len())
                    .any(|e| segment_distance(p, &l[e], &l[(e + 1) % l.len()]) <= self.tol)
        })
    }

    /// The distance from `p` to the union's boundary (`+inf` without members).
    pub fn boundary_distance(&self, p: &Point2<f64>) -> f64 {
        self.pieces
            .iter()
            .map(|(a, b)| segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// The exact signed distance: negative inside the union, positive outside.
    pub fn signed_distance(&self, p: &Point2<f64>) -> f64 {
        let d = self.boundary_distance(p);
        if self.in_closed_union(p) {
            -d
        } else {
            d
        }
    }
}
