//! Shared helpers of the geometry integration tests: random polygons and composites, and an
//! independent brute-force signed distance (dense boundary sampling + winding-number inside
//! test), written without the library's own distance code.
#![allow(dead_code)]

pub mod exact;

use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use nalgebra::Point2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::sync::Arc;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random star-shaped (so simple), generally non-convex polygon around the origin.
pub fn star(rng: &mut ChaCha8Rng, n: usize, rmin: f64, rmax: f64) -> Polygon {
    let verts = (0..n)
        .map(|i| {
            let a = 2.0 * PI * (i as f64 + rng.random_range(-0.3..0.3)) / n as f64;
            let r = rng.random_range(rmin..rmax);
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    Polygon::new(verts).expect("star polygons are simple")
}

/// A composite of `n` members copying one or two random stars, posed at random in a square of
/// side `spread`; owners are `i / 2` when `shared_owners` (so two members share each owner).
pub fn random_composite(
    rng: &mut ChaCha8Rng,
    n: usize,
    spread: f64,
    shared_owners: bool,
) -> Composite {
    let shapes = [
        Arc::new(star(rng, 12, 0.35, 1.0)),
        Arc::new(star(rng, 9, 0.5, 1.0)),
    ];
    let members = (0..n)
        .map(|i| Member {
            polygon: shapes[i % 2].clone(),
            pose: Pose::new(
                rng.random_range(0.0..spread),
                rng.random_range(0.0..spread),
                rng.random_range(-PI..PI),
            ),
            owner: if shared_owners { i / 2 } else { i },
        })
        .collect();
    Composite::new(members)
}

/// `n` members in a ring around the origin: the union has a hole in the middle.
pub fn ring_composite(rng: &mut ChaCha8Rng, n: usize, radius: f64) -> Composite {
    let shape = Arc::new(star(rng, 10, 0.6, 1.0));
    let members = (0..n)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / n as f64;
            Member {
                polygon: shape.clone(),
                pose: Pose::new(radius * a.cos(), radius * a.sin(), a),
                owner: i,
            }
        })
        .collect();
    Composite::new(members)
}

pub fn world_vertices(m: &Member) -> Vec<Point2<f64>> {
    m.polygon
        .vertices()
        .iter()
        .map(|v| m.pose.transform_point(v))
        .collect()
}

/// Winding number of the closed loop around `p` by summing turning angles (independent of the
/// library's crossing-number test).
pub fn winding(p: &Point2<f64>, verts: &[Point2<f64>]) -> i64 {
    let n = verts.len();
    let mut total = 0.0;
    for i in 0..n {
        let a = verts[i] - p;
        let b = verts[(i + 1) % n] - p;
        total += (a.x * b.y - a.y * b.x).atan2(a.dot(&b));
    }
    (total / (2.0 * PI)).round() as i64
}

/// Dense samples of the boundary of the union of the members whose owner is not `exclude`.
pub struct BruteBoundary {
    pub samples: Vec<Point2<f64>>,
    pub loops: Vec<Vec<Point2<f64>>>,
    pub spacing: f64,
}

impl BruteBoundary {
    pub fn new(c: &Composite, exclude: Option<usize>, spacing: f64) -> Self {
        let loops: Vec<Vec<Point2<f64>>> = c
            .members()
            .iter()
            .filter(|m| Some(m.owner) != exclude)
            .map(world_vertices)
            .collect();
        let boxes: Vec<(Point2<f64>, Point2<f64>)> = loops.iter().map(|l| bounds(l)).collect();
        let mut samples = Vec::new();
        for (li, l) in loops.iter().enumerate() {
            for e in 0..l.len() {
                let (a, b) = (l[e], l[(e + 1) % l.len()]);
                let k = ((b - a).norm() / spacing).ceil().max(1.0) as usize;
                for s in 0..k {
                    let q = a + (b - a) * (s as f64 / k as f64);
                    let covered = loops
                        .iter()
                        .enumerate()
                        .any(|(lj, o)| lj != li && in_box(&q, &boxes[lj]) && winding(&q, o) != 0);
                    if !covered {
                        samples.push(q);
                    }
                }
            }
        }
        // Union corners where two loops cross: features shorter than the spacing would be missed
        // by sampling alone.
        for (li, l) in loops.iter().enumerate() {
            for (lj, o) in loops.iter().enumerate().skip(li + 1) {
                for e in 0..l.len() {
                    for f in 0..o.len() {
                        let (a, b) = (l[e], l[(e + 1) % l.len()]);
                        let (c, d) = (o[f], o[(f + 1) % o.len()]);
                        let (r, s) = (b - a, d - c);
                        let den = r.x * s.y - r.y * s.x;
                        if den == 0.0 {
                            continue;
                        }
                        let ac = c - a;
                        let t = (ac.x * s.y - ac.y * s.x) / den;
                        let u = (ac.x * r.y - ac.y * r.x) / den;
                        if !(0.0..=1.0).contains(&t) || !(0.0..=1.0).contains(&u) {
                            continue;
                        }
                        let q = a + r * t;
                        let covered = loops.iter().enumerate().any(|(lk, w)| {
                            lk != li && lk != lj && in_box(&q, &boxes[lk]) && winding(&q, w) != 0
                        });
                        if !covered {
                            samples.push(q);
                        }
                    }
                }
            }
        }
        Self {
            samples,
            loops,
            spacing,
        }
    }

    pub fn inside(&self, p: &Point2<f64>) -> bool {
        self.loops.iter().any(|l| winding(p, l) != 0)
    }

    /// The brute-force signed distance (error at most about `spacing`).
    pub fn signed_distance(&self, p: &Point2<f64>) -> f64 {
        let d = self
            .samples
            .iter()
            .map(|s| (s - p).norm())
            .fold(f64::INFINITY, f64::min);
        if self.inside(p) {
            -d
        } else {
            d
        }
    }
}

pub fn bounds(l: &[Point2<f64>]) -> (Point2<f64>, Point2<f64>) {
    let mut lo = l[0];
    let mut hi = l[0];
    for v in l {
        lo = Point2::new(lo.x.min(v.x), lo.y.min(v.y));
        hi = Point2::new(hi.x.max(v.x), hi.y.max(v.y));
    }
    (lo, hi)
}

fn in_box(p: &Point2<f64>, b: &(Point2<f64>, Point2<f64>)) -> bool {
    p.x >= b.0.x && p.x <= b.1.x && p.y >= b.0.y && p.y <= b.1.y
}

/// Exact distance from `p` to a set of closed loops (segment distances).
pub fn distance_to_loops<'a>(
    p: &Point2<f64>,
    loops: impl IntoIterator<Item = &'a [Point2<f64>]>,
) -> f64 {
    let mut best = f64::INFINITY;
    for l in loops {
        for e in 0..l.len() {
            let (a, b) = (l[e], l[(e + 1) % l.len()]);
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            best = best.min((p - (a + ab * t)).norm());
        }
    }
    best
}

/// Query points: uniform in the composite's bounds (grown by 0.5) and points inside members.
pub fn query_points(
    rng: &mut ChaCha8Rng,
    c: &Composite,
    uniform: usize,
    inside: usize,
) -> Vec<Point2<f64>> {
    let all: Vec<Point2<f64>> = c.members().iter().flat_map(world_vertices).collect();
    let (lo, hi) = bounds(&all);
    let mut pts: Vec<Point2<f64>> = (0..uniform)
        .map(|_| {
            Point2::new(
                rng.random_range(lo.x - 0.5..hi.x + 0.5),
                rng.random_range(lo.y - 0.5..hi.y + 0.5),
            )
        })
        .collect();
    for _ in 0..inside {
        let m = &c.members()[rng.random_range(0..c.len())];
        // Star polygons contain the disc of radius rmin around their origin (rmin >= 0.35).
        let a = rng.random_range(-PI..PI);
        let r = rng.random_range(0.0..0.3);
        pts.push(
            m.pose
                .transform_point(&Point2::new(r * a.cos(), r * a.sin())),
        );
    }
    pts
}
