//! The optional smoothed signed distance (Appendix A ridges): default settings are exactly the
//! exact SDF; the soft minimum stays within its documented bound with the exact sign, is C1
//! across ridges (fine line samples), and its derivatives match finite differences.

mod geometry_support;

use effopt::geometry::composite::{Composite, Member, SdfSettings, Smoothing};
use effopt::geometry::{Polygon, Pose};
use effopt::nlp::check::{check_gradient, CheckOptions};
use geometry_support::*;
use nalgebra::{Point2, Vector2};
use proptest::prelude::*;
use rand::RngExt;
use std::sync::Arc;

fn soft(radius: f64) -> SdfSettings {
    SdfSettings {
        smoothing: Smoothing::SoftMin { radius },
    }
}

fn rect(w: f64, h: f64) -> Arc<Polygon> {
    Arc::new(
        Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(w, 0.0),
            Point2::new(w, h),
            Point2::new(0.0, h),
        ])
        .unwrap(),
    )
}

/// An L: `[0, 2] x [0, 1]` and `[0, 1] x [0, 2]`, concave corner at (1, 1).
fn l_shape(settings: SdfSettings) -> Composite {
    Composite::with_settings(
        vec![
            Member {
                polygon: rect(2.0, 1.0),
                pose: Pose::identity(),
                owner: 0,
            },
            Member {
                polygon: rect(1.0, 2.0),
                pose: Pose::identity(),
                owner: 1,
            },
        ],
        settings,
    )
}

#[test]
fn default_settings_are_bit_identical_to_the_exact_sdf() {
    let mut r = rng(31);
    for n in [2, 8, 20] {
        let exact = random_composite(&mut r, n, 2.0, false);
        let variants = [
            Composite::with_settings(exact.members().to_vec(), SdfSettings::default()),
            Composite::with_settings(
                exact.members().to_vec(),
                SdfSettings {
                    smoothing: Smoothing::None,
                },
            ),
            Composite::with_settings(exact.members().to_vec(), soft(0.0)),
        ];
        let smooth = Composite::with_settings(exact.members().to_vec(), soft(0.2));
        for p in query_points(&mut r, &exact, 40, 40) {
            for ex in [None, Some(1)] {
                let q = exact.signed_distance(&p, ex);
                assert_eq!(q.distance, q.exact_distance());
                for c in &variants {
                    let v = c.signed_distance(&p, ex);
                    assert_eq!(v, q, "p {p:?}");
                    assert_eq!(v.pose_gradients(c), q.pose_gradients(&exact));
                }
                let s = smooth.signed_distance(&p, ex);
                assert_eq!(s.exact_distance().to_bits(), q.distance.to_bits());
                assert_eq!((s.member, s.feature), (q.member, q.feature));
            }
        }
    }
}

#[test]
fn soft_min_stays_within_its_bound_with_the_exact_sign() {
    let mut r = rng(32);
    let mut blended = 0;
    for (n, spread) in [(2, 1.0), (6, 2.0), (25, 4.0)] {
        let exact = random_composite(&mut r, n, spread, false);
        for radius in [0.05, 0.3] {
            let c = Composite::with_settings(exact.members().to_vec(), soft(radius));
            let rounded = Composite::with_settings(
                exact.members().to_vec(),
                SdfSettings {
                    smoothing: Smoothing::Rounded { radius },
                },
            );
            for p in query_points(&mut r, &exact, 80, 80) {
                let phi = exact.signed_distance(&p, None).distance;
                let q = c.signed_distance(&p, None);
                let gap = phi.abs() - q.distance.abs();
                assert!(
                    gap >= 0.0 && gap < radius.min(phi.abs()) + 1e-15,
                    "p {p:?}: {phi} vs {}",
                    q.distance
                );
                if phi != 0.0 {
                    assert_eq!(q.distance < 0.0, phi < 0.0);
                } else {
                    assert_eq!(q.distance, 0.0);
                }
                blended += usize::from(q.blended_features() >= 2);
                assert_eq!(rounded.signed_distance(&p, None).distance, phi - radius);
            }
        }
    }
    assert!(blended > 50, "too few blended queries: {blended}");
}

/// The largest change of the gradient and of the value between consecutive samples of the
/// segment `a -> b`.
fn jumps(c: &Composite, a: Point2<f64>, b: Point2<f64>, n: usize) -> (f64, f64, f64) {
    let (mut dg, mut dv) = (0.0f64, 0.0f64);
    let mut prev: Option<(f64, Vector2<f64>)> = None;
    for i in 0..=n {
        let p = a + (b - a) * (i as f64 / n as f64);
        let q = c.signed_distance(&p, None);
        if let Some((v, g)) = prev {
            dg = dg.max((q.gradient_point() - g).norm());
            dv = dv.max((q.distance - v).abs());
        }
        prev = Some((q.distance, q.gradient_point()));
    }
    (dg, dv, (b - a).norm() / n as f64)
}

#[test]
fn soft_min_is_c1_across_ridges() {
    let exact = l_shape(SdfSettings::default());
    let smooth = l_shape(soft(0.2));
    let lines = [
        // Outside ridge from the concave corner (1, 1) along (1, 1), close to the corner and far.
        (Point2::new(1.3, 1.05), Point2::new(1.05, 1.3)),
        (Point2::new(1.8, 1.3), Point2::new(1.3, 1.8)),
        // Inside ridge of the convex corner (2, 0) along (-1, 1).
        (Point2::new(1.6, 0.2), Point2::new(1.9, 0.5)),
        // Inside ridge of the convex corner (0, 2) along (1, -1).
        (Point2::new(0.2, 1.6), Point2::new(0.5, 1.9)),
    ];
    for (a, b) in lines {
        let (dg_exact, _, _) = jumps(&exact, a, b, 4000);
        assert!(
            dg_exact > 1.0,
            "the exact SDF has a ridge on {a:?} -> {b:?}"
        );
        let (dg, dv, step) = jumps(&smooth, a, b, 4000);
        assert!(dg < 0.02, "gradient jump {dg} on {a:?} -> {b:?}");
        assert!(dv < 1.5 * step, "value jump {dv} on {a:?} -> {b:?}");
    }
    // Across the boundary along an edge's interior the smoothed value is the exact one.
    let (dg, dv, step) = jumps(&smooth, Point2::new(1.6, 0.9), Point2::new(1.6, 1.1), 2000);
    assert!(dg < 1e-9 && dv < 1.0001 * step, "{dg} {dv}");
}

/// x = [p_x, p_y, pose_0 (x, y, theta), pose_1, ...].
fn composite_at(members: &[Member], x: &[f64], s: SdfSettings) -> (Composite, Point2<f64>) {
    let mut ms = members.to_vec();
    for (i, m) in ms.iter_mut().enumerate() {
        m.pose = Pose::new(x[2 + 3 * i], x[3 + 3 * i], x[4 + 3 * i]);
    }
    (Composite::with_settings(ms, s), Point2::new(x[0], x[1]))
}

#[test]
fn soft_min_derivatives_match_finite_differences() {
    let mut r = rng(33);
    let (mut checked, mut multi_member) = (0, 0);
    let mut grads = Vec::with_capacity(16);
    for (n, spread) in [(2, 0.8), (4, 1.2), (8, 2.0)] {
        for round in 0..3 {
            let c = random_composite(&mut r, n, spread, false);
            let settings = soft(0.25);
            let exclude = (round == 2).then(|| r.random_range(0..n));
            let mut x0 = vec![0.0; 2 + 3 * n];
            for (i, m) in c.members().iter().enumerate() {
                x0[2 + 3 * i..5 + 3 * i].copy_from_slice(&m.pose.to_array());
            }
            for p in query_points(&mut r, &c, 8, 8) {
                let mut x = x0.clone();
                x[0] = p.x;
                x[1] = p.y;
                let (cc, pp) = composite_at(c.members(), &x, settings);
                let q = cc.signed_distance(&pp, exclude);
                // Not differentiable on the boundary itself (and at the union's corners).
                if q.exact_distance().abs() < 1e-3 {
                    continue;
                }
                q.pose_gradients_all(&cc, &mut grads);
                multi_member += usize::from(grads.len() >= 2);
                let rep = check_gradient(
                    &x,
                    |x| {
                        let (c, p) = composite_at(c.members(), x, settings);
                        c.signed_distance(&p, exclude).distance
                    },
                    |x, out| {
                        out.fill(0.0);
                        let (c, p) = composite_at(c.members(), x, settings);
                        let q = c.signed_distance(&p, exclude);
                        let g = q.gradient_point();
                        out[0] = g.x;
                        out[1] = g.y;
                        q.for_each_pose_gradient(&c, |m, gp| {
                            out[2 + 3 * m..5 + 3 * m].copy_from_slice(&gp);
                        });
                    },
                    &CheckOptions::default(),
                );
                assert!(rep.passed(), "x = {x:?}, exclude {exclude:?}: {rep}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 80, "checked {checked}");
    assert!(
        multi_member >= 10,
        "only {multi_member} queries depend on several poses"
    );
}

fn star_strategy() -> impl Strategy<Value = Polygon> {
    (3usize..10)
        .prop_flat_map(|n| proptest::collection::vec(0.1f64..1.5, n))
        .prop_map(|r| {
            let n = r.len();
            let v = (0..n)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / n as f64;
                    Point2::new(r[i] * a.cos(), r[i] * a.sin())
                })
                .collect();
            Polygon::new(v).expect("star polygon")
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn smoothing_never_panics_and_keeps_the_sign(
        poly in star_strategy(),
        poses in proptest::collection::vec((-1.5f64..1.5, -1.5f64..1.5, -3.0f64..3.0), 1..7),
        pts in proptest::collection::vec((-3.0f64..3.0, -3.0f64..3.0), 1..12),
        radius in 0.0f64..1.0,
        exclude in proptest::option::of(0usize..7),
    ) {
        let poly = Arc::new(poly);
        let members: Vec<Member> = poses.iter().enumerate().map(|(i, &(x, y, t))| Member {
            polygon: poly.clone(), pose: Pose::new(x, y, t), owner: i,
        }).collect();
        let exact = Composite::new(members.clone());
        let smooth = Composite::with_settings(members.clone(), soft(radius));
        let rounded = Composite::with_settings(members, SdfSettings { smoothing: Smoothing::Rounded { radius } });
        let mut grads = Vec::new();
        for (x, y) in pts {
            let p = Point2::new(x, y);
            let phi = exact.signed_distance(&p, exclude).distance;
            let q = smooth.signed_distance(&p, exclude);
            q.pose_gradients_all(&smooth, &mut grads);
            if !phi.is_finite() {
                prop_assert!(!q.is_finite());
                continue;
            }
            prop_assert!(q.distance.is_finite() && q.gradient_point().iter().all(|g| g.is_finite()));
            if phi.abs() > radius {
                prop_assert_eq!(q.distance < 0.0, phi < 0.0);
            }
            if phi != 0.0 {
                prop_assert_eq!(q.distance < 0.0, phi < 0.0);
            }
            prop_assert!(phi.abs() - q.distance.abs() >= 0.0);
            prop_assert!(phi.abs() - q.distance.abs() <= radius.min(phi.abs()) + 1e-15);
            let qr = rounded.signed_distance(&p, exclude);
            if radius > 0.0 {
                prop_assert_eq!(qr.distance, phi - radius);
            }
        }
    }
}
