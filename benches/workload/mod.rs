//! The composite signed-distance workload shared by benches/composite.rs and benches/parry.rs:
//! one non-convex polygon's snapshots along a wave, and the queries of the evaluation.

use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use nalgebra::Point2;
use std::f64::consts::PI;
use std::sync::Arc;

/// A non-convex 24-gon: radius alternating between 1.0 and 0.7 (a 12-pointed star).
pub fn gon24() -> Polygon {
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
pub fn pose(k: usize, phase: f64) -> Pose {
    let s = k as f64;
    Pose::new(0.25 * s, 0.8 * (0.05 * s + phase).sin(), 0.05 * s + phase)
}

pub fn composite(n: usize, phase: f64) -> Composite {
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
pub fn queries(c: &Composite) -> Vec<(Point2<f64>, usize)> {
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
