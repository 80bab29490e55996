//! parry2d-f64's BVH and point projections against `geometry::composite` on the workload of
//! benches/composite.rs (N snapshots of a rotating, translating non-convex 24-gon; two queries per
//! member, each leaving out its own member, every tenth inside the others' union).
//!
//! Two parry layouts are measured, both answering "signed distance to the union of the members
//! whose owner is not `k`" the only way parry can, as the nearest member boundary with the sign
//! from a point-in-polygon test:
//! - `parry_segments`: one `Bvh` over every member edge in the world frame (rebuilt per state,
//!   like the composite's own edge hierarchy), leaves projected with `Segment::project_local_point`.
//! - `parry_polyline`: one `Bvh` over the members' boxes, each leaf a projection on the shared
//!   polygon's closed `Polyline` (its own inner `Bvh`) in the member's frame, so a new state
//!   rebuilds only N boxes.
//!
//! Before timing, every answer is checked against `Composite::signed_distance`: the outside
//! queries must agree to 1e-12 (they do); the inside ones are counted where they differ, because
//! the nearest member edge is not the union's boundary when it lies inside another member.
//!
//! Run: `cargo bench --bench parry`. Results: docs/geometry.md ("parry2d-f64 measured").

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use effopt::geometry::composite::Composite;
use effopt::geometry::{Polygon, Pose};
use nalgebra::Point2;
use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::{Pose2, Vector};
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy};
use parry2d_f64::query::PointQuery;
use parry2d_f64::shape::{Polyline, Segment};
use parry2d_f64::utils::point_in_poly2d;
use std::hint::black_box;
use std::time::Duration;

mod workload;
use workload::{composite, gon24, pose, queries};

fn vector(p: &Point2<f64>) -> Vector {
    Vector::new(p.x, p.y)
}

/// Signed distance (negative inside) from the nearest boundary found and the inside test.
fn signed(inside: bool, d: f64) -> f64 {
    if inside {
        -d
    } else {
        d
    }
}

/// Every member edge in the world frame under one parry `Bvh`.
struct Segments {
    segments: Vec<(Segment, usize)>,
    loops: Vec<Vec<Vector>>,
    boxes: Bvh,
    edges: Bvh,
}

impl Segments {
    fn build(polygon: &Polygon, poses: &[Pose]) -> Self {
        let loops: Vec<Vec<Vector>> = poses
            .iter()
            .map(|q| {
                polygon
                    .vertices()
                    .iter()
                    .map(|v| vector(&q.transform_point(v)))
                    .collect()
            })
            .collect();
        let mut segments = Vec::with_capacity(loops.len() * polygon.len());
        for (owner, l) in loops.iter().enumerate() {
            for i in 0..l.len() {
                segments.push((Segment::new(l[i], l[(i + 1) % l.len()]), owner));
            }
        }
        let edge_boxes: Vec<Aabb> = segments.iter().map(|(s, _)| s.local_aabb()).collect();
        let member_boxes: Vec<Aabb> = loops
            .iter()
            .map(|l| Aabb::from_points(l.iter().copied()))
            .collect();
        Self {
            segments,
            loops,
            boxes: Bvh::from_leaves(BvhBuildStrategy::Binned, &member_boxes),
            edges: Bvh::from_leaves(BvhBuildStrategy::Binned, &edge_boxes),
        }
    }

    fn signed_distance(&self, p: &Point2<f64>, exclude: usize) -> f64 {
        let v = vector(p);
        let point_box = Aabb::new(v, v);
        let inside = self
            .boxes
            .intersect_aabb(&point_box)
            .any(|m| m as usize != exclude && point_in_poly2d(v, &self.loops[m as usize]));
        let best = self.edges.project_point(v, f64::MAX, |i, _| {
            let (s, owner) = &self.segments[i as usize];
            (*owner != exclude).then(|| s.project_local_point(v, true))
        });
        signed(inside, best.map_or(f64::INFINITY, |(_, (d, _))| d))
    }
}

/// One shared closed `Polyline` in the polygon's frame, one parry `Bvh` over the posed members.
struct Polylines {
    polyline: Polyline,
    local: Vec<Vector>,
    poses: Vec<Pose2>,
    boxes: Bvh,
}

impl Polylines {
    fn new(polygon: &Polygon) -> Self {
        let local: Vec<Vector> = polygon.vertices().iter().map(vector).collect();
        let n = local.len() as u32;
        let indices = (0..n).map(|i| [i, (i + 1) % n]).collect();
        Self {
            polyline: Polyline::new(local.clone(), Some(indices)),
            local,
            poses: Vec::new(),
            boxes: Bvh::new(),
        }
    }

    fn set_poses(&mut self, poses: &[Pose]) {
        self.poses = poses
            .iter()
            .map(|q| Pose2::new(Vector::new(q.x, q.y), q.theta))
            .collect();
        let boxes: Vec<Aabb> = self
            .poses
            .iter()
            .map(|q| Aabb::from_points(self.local.iter().map(|v| q.transform_point(*v))))
            .collect();
        self.boxes = Bvh::from_leaves(BvhBuildStrategy::Binned, &boxes);
    }

    fn signed_distance(&self, p: &Point2<f64>, exclude: usize) -> f64 {
        let v = vector(p);
        let point_box = Aabb::new(v, v);
        let inside = self.boxes.intersect_aabb(&point_box).any(|m| {
            m as usize != exclude
                && point_in_poly2d(
                    self.poses[m as usize].inverse_transform_point(v),
                    &self.local,
                )
        });
        let best = self.boxes.project_point(v, f64::MAX, |m, _| {
            if m as usize == exclude {
                return None;
            }
            let q = &self.poses[m as usize];
            let mut proj = self
                .polyline
                .project_local_point(q.inverse_transform_point(v), false);
            proj.point = q.transform_point(proj.point);
            Some(proj)
        });
        signed(inside, best.map_or(f64::INFINITY, |(_, (d, _))| d))
    }
}

/// Checks parry's answers against the composite's; returns the inside queries that differ.
fn check(
    c: &Composite,
    qs: &[(Point2<f64>, usize)],
    f: impl Fn(&Point2<f64>, usize) -> f64,
) -> usize {
    let mut wrong_inside = 0;
    for (p, k) in qs {
        let own = c.signed_distance(p, Some(*k)).distance;
        let theirs = f(p, *k);
        let agree = (own - theirs).abs() <= 1e-12 * (1.0 + own.abs());
        if c.contains(p, Some(*k)) {
            wrong_inside += usize::from(!agree);
        } else {
            assert!(agree, "outside query {p}: composite {own}, parry {theirs}");
        }
    }
    wrong_inside
}

fn bench(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("parry_vs_composite");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    let polygon = gon24();
    for n in [10usize, 50, 200, 800] {
        let mut c = composite(n, 0.0);
        let qs = queries(&c);
        let outside: Vec<_> = qs
            .iter()
            .copied()
            .filter(|(p, k)| !c.contains(p, Some(*k)))
            .collect();
        let poses: [Vec<Pose>; 2] = [
            (0..n).map(|k| pose(k, 0.0)).collect(),
            (0..n).map(|k| pose(k, 1e-3)).collect(),
        ];
        let segments = Segments::build(&polygon, &poses[0]);
        let mut polylines = Polylines::new(&polygon);
        polylines.set_poses(&poses[0]);
        let inside_count = qs.len() - outside.len();
        let wrong_segments = check(&c, &qs, |p, k| segments.signed_distance(p, k));
        let wrong_polylines = check(&c, &qs, |p, k| polylines.signed_distance(p, k));
        eprintln!(
            "N = {n}: {} outside queries agree to 1e-12; inside queries differing from the \
             composite: parry_segments {wrong_segments}/{inside_count}, parry_polyline \
             {wrong_polylines}/{inside_count}",
            outside.len()
        );

        // Per query outside, caches warm.
        black_box(c.signed_distance(&outside[0].0, Some(outside[0].1)));
        let per_query = |name: &str, f: &dyn Fn(&Point2<f64>, usize) -> f64, g: &mut _| {
            let g: &mut criterion::BenchmarkGroup<_> = g;
            g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                let mut i = 0;
                b.iter(|| {
                    let (p, k) = outside[i % outside.len()];
                    i += 1;
                    black_box(f(&p, k))
                })
            });
        };
        per_query(
            "composite_query_outside",
            &|p, k| c.signed_distance(p, Some(k)).distance,
            &mut g,
        );
        per_query(
            "parry_segments_query_outside",
            &|p, k| segments.signed_distance(p, k),
            &mut g,
        );
        per_query(
            "parry_polyline_query_outside",
            &|p, k| polylines.signed_distance(p, k),
            &mut g,
        );

        // New poses, then the outside queries (the part parry answers right).
        g.bench_with_input(
            BenchmarkId::new("composite_state_outside", n),
            &n,
            |b, _| {
                let mut flip = 0;
                b.iter(|| {
                    flip ^= 1;
                    c.set_poses(poses[flip].iter().copied());
                    let s: f64 = outside
                        .iter()
                        .map(|(p, k)| c.signed_distance(p, Some(*k)).distance)
                        .sum();
                    black_box(s)
                })
            },
        );
        g.bench_with_input(
            BenchmarkId::new("parry_segments_state_outside", n),
            &n,
            |b, _| {
                let mut flip = 0;
                b.iter(|| {
                    flip ^= 1;
                    let s = Segments::build(&polygon, &poses[flip]);
                    let d: f64 = outside.iter().map(|(p, k)| s.signed_distance(p, *k)).sum();
                    black_box(d)
                })
            },
        );
        g.bench_with_input(
            BenchmarkId::new("parry_polyline_state_outside", n),
            &n,
            |b, _| {
                let mut flip = 0;
                b.iter(|| {
                    flip ^= 1;
                    polylines.set_poses(&poses[flip]);
                    let d: f64 = outside
                        .iter()
                        .map(|(p, k)| polylines.signed_distance(p, *k))
                        .sum();
                    black_box(d)
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
