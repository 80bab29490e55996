//! Property tests: random polygons and query points never panic, the sign of the composite's
//! signed distance agrees with an independent winding-number inside test, and its magnitude
//! never exceeds the distance to any non-excluded member's boundary... from outside it equals it.

mod geometry_support;

use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use geometry_support::{distance_to_loops, winding, world_vertices};
use nalgebra::Point2;
use proptest::prelude::*;
use std::f64::consts::PI;
use std::sync::Arc;

fn star_strategy() -> impl Strategy<Value = Polygon> {
    (3usize..14)
        .prop_flat_map(|n| {
            (
                proptest::collection::vec(0.05f64..2.0, n),
                proptest::collection::vec(-0.45f64..0.45, n),
            )
        })
        .prop_map(|(r, j)| {
            let n = r.len();
            let v = (0..n)
                .map(|i| {
                    let a = 2.0 * PI * (i as f64 + j[i]) / n as f64;
                    Point2::new(r[i] * a.cos(), r[i] * a.sin())
                })
                .collect();
            Polygon::new(v).expect("star polygon")
        })
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (-2.0f64..2.0, -2.0f64..2.0, -4.0f64..4.0).prop_map(|(x, y, t)| Pose::new(x, y, t))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn arbitrary_vertex_lists_never_panic(v in proptest::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 0..12)) {
        let _ = Polygon::new(v.into_iter().map(|(x, y)| Point2::new(x, y)).collect());
    }

    #[test]
    fn sign_agrees_with_winding(
        polys in proptest::collection::vec(star_strategy(), 1..4),
        poses in proptest::collection::vec(pose_strategy(), 1..9),
        pts in proptest::collection::vec((-4.0f64..4.0, -4.0f64..4.0), 1..20),
        exclude in proptest::option::of(0usize..9),
    ) {
        let shapes: Vec<Arc<Polygon>> = polys.into_iter().map(Arc::new).collect();
        let members: Vec<Member> = poses.iter().enumerate().map(|(i, &pose)| Member {
            polygon: shapes[i % shapes.len()].clone(), pose, owner: i % 5,
        }).collect();
        let c = Composite::new(members);
        let kept: Vec<Vec<Point2<f64>>> = c.members().iter().filter(|m| Some(m.owner) != exclude).map(world_vertices).collect();
        for (x, y) in pts {
            let p = Point2::new(x, y);
            let q = c.signed_distance(&p, exclude);
            if kept.is_empty() {
                prop_assert!(!q.is_finite());
                continue;
            }
            let inside = kept.iter().any(|l| winding(&p, l) != 0);
            let to_members = distance_to_loops(&p, kept.iter().map(|l| l.as_slice()));
            if q.distance.abs() > 1e-9 {
                prop_assert_eq!(q.distance < 0.0, inside);
            }
            // The union's boundary lies on the members' boundaries: never nearer than them.
            prop_assert!(q.distance.abs() >= to_members - 1e-9);
            if !inside {
                prop_assert!((q.distance - to_members).abs() < 1e-9);
            }
            let g = q.gradient_point();
            prop_assert!((g.norm() - 1.0).abs() < 1e-9);
        }
    }
}
