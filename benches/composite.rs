//! Signed distance to composites of N snapshots of a rotating, translating 24-gon (the thesis's
//! composite shapes, Sec. 2.3): seconds per query outside, per query inside, and per full
//! evaluation (new poses, then N x 2 queries each leaving out its own member, 10% inside).
//! Degenerate layouts (group `composite_sdf_degenerate`): full evaluations of N snapshots that
//! coincide up to rounding (the effector following the object) and of N snapshots sliding along
//! their own bottom edge (shared edge lines), with queries on the shared edges.
//!
//! Run: `cargo bench --bench composite`. Results and the measured exponent: docs/geometry.md.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use nalgebra::Point2;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

mod workload;
use workload::{composite, gon24, pose, queries};

fn bench(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("composite_sdf");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for n in [10usize, 50, 200, 800] {
        let c = composite(n, 0.0);
        let qs = queries(&c);
        let inside: Vec<_> = qs.iter().copied().step_by(10).collect();
        let outside: Vec<_> = qs
            .iter()
            .copied()
            .filter(|(p, k)| !c.contains(p, Some(*k)))
            .collect();
        assert!(inside.iter().all(|(p, k)| c.contains(p, Some(*k))));
        // Warm caches: per-query timings exclude the per-state builds.
        black_box(c.signed_distance(&inside[0].0, Some(inside[0].1)));
        g.bench_with_input(BenchmarkId::new("query_outside", n), &n, |b, _| {
            let mut i = 0;
            b.iter(|| {
                let (p, k) = outside[i % outside.len()];
                i += 1;
                black_box(c.signed_distance(&p, Some(k)).distance)
            })
        });
        g.bench_with_input(BenchmarkId::new("query_inside", n), &n, |b, _| {
            let mut i = 0;
            b.iter(|| {
                let (p, k) = inside[i % inside.len()];
                i += 1;
                black_box(c.signed_distance(&p, Some(k)).distance)
            })
        });
        let poses: [Vec<Pose>; 2] = [
            (0..n).map(|k| pose(k, 0.0)).collect(),
            (0..n).map(|k| pose(k, 1e-3)).collect(),
        ];
        let mut c = composite(n, 0.0);
        g.bench_with_input(BenchmarkId::new("full_evaluation", n), &n, |b, _| {
            let mut flip = 0;
            b.iter(|| {
                // New poses every evaluation, as in an NLP iteration: caches rebuilt.
                flip ^= 1;
                c.set_poses(poses[flip].iter().copied());
                let mut s = 0.0;
                for (p, k) in &qs {
                    s += c.signed_distance(p, Some(*k)).distance;
                }
                black_box(s)
            })
        });
    }
    g.finish();
}

/// A 1 x 0.5 rectangle (its bottom edge along the slide direction) and a 24-gon star.
fn degenerate_shapes() -> [Arc<Polygon>; 2] {
    let rect = Polygon::new(vec![
        Point2::new(-0.5, -0.25),
        Point2::new(0.5, -0.25),
        Point2::new(0.5, 0.25),
        Point2::new(-0.5, 0.25),
    ])
    .unwrap();
    [Arc::new(rect), Arc::new(gon24())]
}

/// Snapshot `k` seen from the effector: following the object (`E[k]^-1 O[k]` with `E[k] = O[k] X`,
/// the same pose up to rounding) or sliding along the bottom edge (0.01 per step, shifted by
/// `phase` along it).
fn degenerate_pose(follow: bool, k: usize, phase: f64) -> Pose {
    let o = pose(k, phase);
    if follow {
        let grip = Pose::new(0.1, -0.2, 0.3);
        o.compose(&grip).inverse().compose(&o)
    } else {
        let (s, c) = 0.3f64.sin_cos();
        let d = 0.01 * k as f64 + phase;
        Pose::new(d * c, d * s, 0.3)
    }
}

fn bench_degenerate(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("composite_sdf_degenerate");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for (name, follow) in [("follow", true), ("slide", false)] {
        for (shape, poly) in ["rect", "gon24"].into_iter().zip(degenerate_shapes()) {
            for n in [10usize, 50, 200] {
                let poses: [Vec<Pose>; 2] = [0.0, 1e-3]
                    .map(|phase| (0..n).map(|k| degenerate_pose(follow, k, phase)).collect());
                let mut c = Composite::new(
                    poses[0]
                        .iter()
                        .enumerate()
                        .map(|(k, &pose)| Member {
                            polygon: poly.clone(),
                            pose,
                            owner: k,
                        })
                        .collect(),
                );
                // Two queries per member: on its first edge (on the shared boundary) and at
                // its centre (inside the others' union).
                let qs: Vec<(Point2<f64>, usize)> = (0..2 * n)
                    .map(|j| {
                        let k = j / 2;
                        let m = c.member(k);
                        let (a, b) = m.polygon.edge(0);
                        let local = if j % 2 == 0 {
                            Point2::from((a.coords + b.coords) * 0.5)
                        } else {
                            m.polygon.centroid()
                        };
                        (m.pose.transform_point(&local), k)
                    })
                    .collect();
                let id = BenchmarkId::new(format!("{name}_{shape}"), n);
                g.bench_with_input(id, &n, |b, _| {
                    let mut flip = 0;
                    b.iter(|| {
                        flip ^= 1;
                        c.set_poses(poses[flip].iter().copied());
                        let mut s = 0.0;
                        for (p, k) in &qs {
                            s += c.signed_distance(p, Some(*k)).distance;
                        }
                        black_box(s)
                    })
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench, bench_degenerate);
criterion_main!(benches);
