//! Signed distance to composites of N snapshots of a rotating, translating 24-gon (the thesis's
//! composite shapes, Sec. 2.3): seconds per query outside, per query inside, and per full
//! evaluation (new poses, then N x 2 queries each leaving out its own member, 10% inside).
//!
//! Run: `cargo bench --bench composite`. Results and the measured exponent: docs/geometry.md.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use nalgebra::Point2;
use std::f64::consts::PI;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

/// A non-convex 24-gon: radius alternating between 1.0 and 0.7 (a 12-pointed star).
fn gon24() -> Polygon {
    let v = (0..24)
        .map(|i| {
            let a = 2.0 * PI * i as f64 / 24.0;
            let r = if i % 2 == 0 { 1.0 } else { 0.7 };
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect();
    Polygon::new(v).unwrap()
}

/// Snapshot `k` of the object's motion: 0.25 per step along a gentle wave, 0.05 rad per step.
fn pose(k: usize, phase: f64) -> Pose {
    let s = k as f64;
    Pose::new(0.25 * s, 0.8 * (0.05 * s + phase).sin(), 0.05 * s + phase)
}

fn composite(n: usize, phase: f64) -> Composite {
    let poly = Arc::new(gon24());
    Composite::new(
        (0..n)
            .map(|k| Member {
                polygon: poly.clone(),
                pose: pose(k, phase),
                owner: k,
            })
            .collect(),
    )
}

/// The evaluation's queries: two per member `k`, excluding owner `k`; every tenth is inside the
/// union of the other members (the centre of member `k`, covered by its neighbours), the rest
/// outside (above the swept band).
fn queries(c: &Composite) -> Vec<(Point2<f64>, usize)> {
    let n = c.len();
    (0..2 * n)
        .map(|j| {
            let k = j / 2;
            let centre = c.member(k).pose.transform_point(&Point2::origin());
            let p = if j % 10 == 0 {
                centre
            } else {
                centre + nalgebra::Vector2::new(0.1 * (j % 7) as f64, 2.2)
            };
            (p, k)
        })
        .collect()
}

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

criterion_group!(benches, bench);
criterion_main!(benches);
