//! Signed distance to composites against independent brute force and against the i_overlay
//! union, and its derivatives against finite differences (effopt::nlp::check).

mod geometry_support;

use effopt::geometry::boolean::{regions_contain, union_posed, Region};
use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::Pose;
use effopt::nlp::check::{check_gradient, CheckOptions};
use geometry_support::*;
use nalgebra::Point2;
use rand::RngExt;

fn owners(c: &Composite) -> Vec<usize> {
    let mut o: Vec<usize> = c.members().iter().map(|m| m.owner).collect();
    o.dedup();
    o
}

/// Checks every query point against the sampled brute force; returns how many points were
/// inside two or more non-excluded members.
fn check_against_brute(c: &Composite, exclude: Option<usize>, pts: &[Point2<f64>]) -> usize {
    let brute = BruteBoundary::new(c, exclude, 0.004);
    let mut multi = 0;
    for p in pts {
        let q = c.signed_distance(p, exclude);
        let b = brute.signed_distance(p);
        assert!(
            (q.distance - b).abs() <= 1.5 * brute.spacing,
            "p = {p:?}, exclude {exclude:?}: sdf {} vs brute {b}",
            q.distance
        );
        if q.distance.abs() > 1e-9 {
            assert_eq!(q.distance < 0.0, brute.inside(p), "sign at {p:?}");
        }
        let covering = brute.loops.iter().filter(|l| winding(p, l) != 0).count();
        if covering >= 2 {
            multi += 1;
        }
        // The reported closest point is on the reported member's polygon and at the distance.
        let m = c.member(q.member);
        assert_eq!(m.owner, q.owner);
        assert_ne!(Some(q.owner), exclude);
        let w = m.pose.transform_point(&q.closest_local);
        assert!(((w - p).norm() - q.distance.abs()).abs() < 1e-9);
    }
    multi
}

#[test]
fn sdf_matches_brute_force_on_random_composites() {
    let mut rng = rng(11);
    let mut multi = 0;
    for (n, spread, shared) in [
        (2, 1.0, false),
        (5, 2.0, true),
        (12, 3.0, false),
        (30, 5.0, true),
        (60, 7.0, false),
    ] {
        let c = random_composite(&mut rng, n, spread, shared);
        let pts = query_points(&mut rng, &c, 60, 60);
        multi += check_against_brute(&c, None, &pts);
        let os = owners(&c);
        for _ in 0..2 {
            let k = os[rng.random_range(0..os.len())];
            multi += check_against_brute(&c, Some(k), &pts);
        }
    }
    assert!(multi > 50, "too few points inside several members: {multi}");
}

#[test]
fn sdf_in_the_hole_of_a_ring() {
    let mut rng = rng(12);
    let c = ring_composite(&mut rng, 14, 2.5);
    let union = union_posed(c.members().iter().map(|m| (m.polygon.as_ref(), m.pose)));
    assert_eq!(union.len(), 1);
    assert_eq!(union[0].holes.len(), 1, "the ring's union has a hole");
    let mut pts: Vec<Point2<f64>> = (0..40)
        .map(|_| Point2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)))
        .collect();
    pts.push(Point2::origin());
    for p in &pts {
        assert!(!regions_contain(&union, p));
        assert!(c.signed_distance(p, None).distance > 0.0);
    }
    check_against_brute(&c, None, &pts);
    check_against_brute(&c, Some(3), &pts);
}

fn exact_against_union(c: &Composite, exclude: Option<usize>, pts: &[Point2<f64>]) {
    let union: Vec<Region> = union_posed(
        c.members()
            .iter()
            .filter(|m| Some(m.owner) != exclude)
            .map(|m| (m.polygon.as_ref(), m.pose)),
    );
    for p in pts {
        let d = distance_to_loops(p, union.iter().flat_map(|r| r.loops()));
        let s = if regions_contain(&union, p) { -d } else { d };
        let q = c.signed_distance(p, exclude);
        assert!(
            (q.distance - s).abs() < 1e-7,
            "p {p:?} exclude {exclude:?}: {} vs union {s}",
            q.distance
        );
    }
}

#[test]
fn sdf_equals_distance_to_the_i_overlay_union() {
    let mut rng = rng(13);
    for (n, spread) in [(3, 1.0), (20, 4.0), (60, 7.0)] {
        let c = random_composite(&mut rng, n, spread, false);
        let pts = query_points(&mut rng, &c, 200, 200);
        exact_against_union(&c, None, &pts);
        for k in [0, n / 2, n - 1] {
            exact_against_union(&c, Some(k), &pts);
        }
    }
}

#[test]
fn pose_changes_invalidate_the_cache() {
    let mut rng = rng(14);
    let mut c = random_composite(&mut rng, 10, 2.0, false);
    let pts = query_points(&mut rng, &c, 50, 50);
    exact_against_union(&c, Some(2), &pts);
    c.set_member_pose(4, Pose::new(0.3, 0.2, 1.0));
    exact_against_union(&c, Some(2), &pts);
    c.set_poses((0..10).map(|i| Pose::new(i as f64 * 0.4, 0.0, 0.1 * i as f64)));
    exact_against_union(&c, None, &pts);
}

#[test]
fn everything_excluded_gives_infinity() {
    let mut rng = rng(15);
    let c = random_composite(&mut rng, 1, 1.0, false);
    let q = c.signed_distance(&Point2::new(0.0, 0.0), Some(0));
    assert!(!q.is_finite());
    assert_eq!(q.gradient_member_pose(&c), [0.0; 3]);
    let at = c.member(0).pose.transform_point(&Point2::origin());
    assert!(c.signed_distance(&at, None).distance < 0.0);
}

/// x = [p_x, p_y, pose_0 (x, y, theta), pose_1, ...].
fn sdf_of(members: &[Member], x: &[f64]) -> (Composite, Point2<f64>) {
    let mut ms = members.to_vec();
    for (i, m) in ms.iter_mut().enumerate() {
        m.pose = Pose::new(x[2 + 3 * i], x[3 + 3 * i], x[4 + 3 * i]);
    }
    (Composite::new(ms), Point2::new(x[0], x[1]))
}

/// The closest feature (member, feature, crossing member) at `x`.
fn feature_at(
    members: &[Member],
    x: &[f64],
    exclude: Option<usize>,
) -> (usize, String, Option<(usize, usize)>) {
    let (c, p) = sdf_of(members, x);
    let q = c.signed_distance(&p, exclude);
    (
        q.member,
        format!("{:?}", q.feature),
        q.crossing.map(|k| (k.member, k.edge)),
    )
}

/// Checks the gradient w.r.t. the point and every pose at `x` unless the closest feature changes
/// within a small neighbourhood (a ridge or a feature switch, where it is undefined). Returns
/// whether it checked and whether the feature was a crossing.
fn check_derivatives_at(members: &[Member], x: &[f64], exclude: Option<usize>) -> Option<bool> {
    let f0 = feature_at(members, x, exclude);
    for j in 0..x.len() {
        for s in [-1e-5, 1e-5] {
            let mut y = x.to_vec();
            y[j] += s;
            if feature_at(members, &y, exclude) != f0 {
                return None;
            }
        }
    }
    let rep = check_gradient(
        x,
        |x| {
            let (c, p) = sdf_of(members, x);
            c.signed_distance(&p, exclude).distance
        },
        |x, out| {
            out.fill(0.0);
            let (c, p) = sdf_of(members, x);
            let q = c.signed_distance(&p, exclude);
            let g = q.gradient_point();
            out[0] = g.x;
            out[1] = g.y;
            for (m, gp) in q.pose_gradients(&c).into_iter().flatten() {
                out[2 + 3 * m..5 + 3 * m].copy_from_slice(&gp);
            }
        },
        &CheckOptions::default(),
    );
    assert!(rep.passed(), "x = {x:?}, exclude {exclude:?}: {rep}");
    Some(f0.2.is_some())
}

#[test]
fn derivatives_match_finite_differences() {
    let mut rng = rng(16);
    let (mut checked, mut skipped, mut crossings) = (0, 0, 0);
    for (n, spread) in [(2, 0.8), (6, 1.5), (15, 2.5)] {
        for round in 0..3 {
            let c = random_composite(&mut rng, n, spread, false);
            let pts = query_points(&mut rng, &c, 6, 6);
            let mut x0 = vec![0.0; 2 + 3 * n];
            for (i, m) in c.members().iter().enumerate() {
                x0[2 + 3 * i..5 + 3 * i].copy_from_slice(&m.pose.to_array());
            }
            let exclude = if round == 0 {
                None
            } else {
                Some(rng.random_range(0..n))
            };
            for p in pts {
                let mut x = x0.clone();
                x[0] = p.x;
                x[1] = p.y;
                match check_derivatives_at(c.members(), &x, exclude) {
                    Some(cr) => {
                        checked += 1;
                        crossings += usize::from(cr);
                    }
                    None => skipped += 1,
                }
            }
        }
    }
    assert!(
        checked >= 4 * skipped,
        "checked {checked}, skipped {skipped}"
    );
    let _ = crossings;
}

#[test]
fn derivatives_at_union_crossings() {
    // Inside points whose closest boundary point is where two members' edges cross: the
    // distance depends on both poses.
    let mut rng = rng(17);
    let mut found = 0;
    for _ in 0..400 {
        let c = random_composite(&mut rng, 2, 0.9, false);
        let p = query_points(&mut rng, &c, 0, 1)[0];
        let q = c.signed_distance(&p, None);
        if q.crossing.is_none() {
            continue;
        }
        let mut x = vec![p.x, p.y];
        for m in c.members() {
            x.extend(m.pose.to_array());
        }
        if check_derivatives_at(c.members(), &x, None) == Some(true) {
            found += 1;
        }
        if found >= 15 {
            break;
        }
    }
    assert!(found >= 15, "only {found} crossing points checked");
}

#[test]
fn composite_is_send_and_sync() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Composite>();
}
