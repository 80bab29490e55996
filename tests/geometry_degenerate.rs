//! The exact signed distance on degenerate unions (thesis Eq. (2.2)): coincident members,
//! members sharing an edge line, members touching at vertices, rotated copies about a shared
//! vertex, and points exactly on shared edges and vertices. Hand-computed values, checked also
//! against the exact brute-force reference of `geometry_support::exact`.

mod geometry_support;

use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use geometry_support::exact::ExactUnion;
use nalgebra::Point2;
use std::f64::consts::FRAC_PI_2;
use std::sync::Arc;

fn unit_square() -> Arc<Polygon> {
    Arc::new(
        Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap(),
    )
}

fn composite(poses: &[Pose]) -> Composite {
    let sq = unit_square();
    Composite::new(
        poses
            .iter()
            .enumerate()
            .map(|(k, &pose)| Member {
                polygon: sq.clone(),
                pose,
                owner: k,
            })
            .collect(),
    )
}

/// Asserts `phi(p)` (leaving out `exclude`) equals `expected` within `1e-9`, agrees with the
/// brute-force reference, and that the reported closest point is at the reported distance.
fn expect(c: &Composite, exclude: Option<usize>, p: (f64, f64), expected: f64) {
    let p = Point2::new(p.0, p.1);
    let q = c.signed_distance(&p, exclude);
    assert!(
        (q.distance - expected).abs() <= 1e-9,
        "phi({p:?}) leaving out {exclude:?} = {}, expected {expected}",
        q.distance
    );
    let reference = ExactUnion::new(c, exclude).signed_distance(&p);
    assert!(
        (reference - expected).abs() <= 1e-9,
        "the reference gives {reference} at {p:?}, expected {expected}"
    );
    let m = c.member(q.member);
    assert_ne!(Some(m.owner), exclude);
    let w = m.pose.transform_point(&q.closest_local);
    assert!(((w - p).norm() - q.distance.abs()).abs() <= 1e-9);
    assert!((q.gradient_point().norm() - 1.0).abs() <= 1e-9);
}

#[test]
fn coincident_members() {
    // The effector following the object: every snapshot identical.
    let c = composite(&[Pose::identity(); 5]);
    for exclude in [None, Some(0), Some(3)] {
        expect(&c, exclude, (0.5, 0.0), 0.0);
        expect(&c, exclude, (1.0, 0.5), 0.0);
        expect(&c, exclude, (0.0, 0.0), 0.0);
        expect(&c, exclude, (1.0, 1.0), 0.0);
        expect(&c, exclude, (0.5, 0.5), -0.5);
        expect(&c, exclude, (0.5, 0.25), -0.25);
        expect(&c, exclude, (0.5, -1e-3), 1e-3);
        expect(&c, exclude, (0.5, 1e-7), -1e-7);
    }
}

#[test]
fn members_sharing_an_edge_line() {
    // An object sliding along its own bottom edge: [0, 2.2] x [0, 1] as five squares.
    let poses: Vec<Pose> = (0..5)
        .map(|k| Pose::new(0.3 * k as f64, 0.0, 0.0))
        .collect();
    let c = composite(&poses);
    for x in [0.15, 0.3, 0.45, 0.6, 1.0, 1.3, 2.0] {
        expect(&c, None, (x, 0.0), 0.0);
        expect(&c, None, (x, 1.0), 0.0);
        expect(&c, None, (x, -1e-6), 1e-6);
        expect(&c, None, (x, 1e-3), -1e-3);
        expect(&c, Some(2), (x, 0.0), 0.0);
    }
    expect(&c, None, (1.0, 0.5), -0.5);
    // On member 1's left edge, inside member 0.
    expect(&c, None, (0.3, 0.5), -0.3);
    // Leaving out member 0, that edge is the union's.
    expect(&c, Some(0), (0.3, 0.5), 0.0);
    expect(&c, Some(0), (0.2, 0.5), 0.1);
    expect(&c, Some(0), (0.35, 0.5), -0.05);
}

#[test]
fn members_sliding_along_a_rotated_edge_line() {
    // The same slide seen from a turned frame: the shared lines are collinear only to rounding.
    let theta = 0.7_f64;
    let (s, co) = theta.sin_cos();
    let poses: Vec<Pose> = (0..5)
        .map(|k| Pose::new(0.3 * k as f64 * co + 0.1, 0.3 * k as f64 * s - 0.2, theta))
        .collect();
    let c = composite(&poses);
    let frame = |x: f64, y: f64| (0.1 + co * x - s * y, -0.2 + s * x + co * y);
    for x in [0.15, 0.3, 0.45, 0.6, 1.0, 1.3, 2.0] {
        expect(&c, None, frame(x, 0.0), 0.0);
        expect(&c, None, frame(x, 1.0), 0.0);
        expect(&c, None, frame(x, -1e-6), 1e-6);
        expect(&c, None, frame(x, 1e-3), -1e-3);
        expect(&c, Some(2), frame(x, 0.0), 0.0);
    }
    expect(&c, None, frame(1.0, 0.5), -0.5);
    expect(&c, None, frame(0.3, 0.5), -0.3);
}

#[test]
fn members_touching_at_a_vertex() {
    let c = composite(&[Pose::identity(), Pose::new(1.0, 1.0, 0.0)]);
    expect(&c, None, (1.0, 1.0), 0.0);
    expect(&c, None, (0.999, 0.999), -1e-3);
    expect(&c, None, (1.001, 0.999), 1e-3);
    expect(&c, None, (1.5, 1.0), 0.0);
    expect(&c, Some(1), (1.5, 1.0), 0.5);
    // A square standing on the other's top edge: the overlap [0.5, 1] x {1} is a seam inside
    // the union, the rest of the top edge is boundary.
    let c = composite(&[Pose::identity(), Pose::new(0.5, 1.0, 0.0)]);
    expect(&c, None, (0.75, 1.0), -0.25);
    expect(&c, None, (0.25, 1.0), 0.0);
    expect(&c, None, (0.25, 1.001), 1e-3);
    expect(&c, Some(1), (0.75, 1.0), 0.0);
    expect(&c, Some(0), (0.75, 1.0), 0.0);
    // A turned square with a vertex on the other's top edge, and one touching its corner.
    let c = composite(&[
        Pose::identity(),
        Pose::new(0.5, 1.0, 0.3),
        Pose::new(1.0, 0.0, -0.4),
    ]);
    expect(&c, None, (0.5, 1.0), 0.0);
    expect(&c, None, (1.0, 0.0), 0.0);
    expect(&c, None, (0.2, 1.0), 0.0);
}

#[test]
fn rotated_copies_about_a_shared_vertex() {
    // Four quarter turns about the origin fill [-1, 1]^2: the shared vertex and the seams are
    // inside the union.
    let poses: Vec<Pose> = (0..4)
        .map(|k| Pose::new(0.0, 0.0, FRAC_PI_2 * k as f64))
        .collect();
    let c = composite(&poses);
    expect(&c, None, (0.0, 0.0), -1.0);
    expect(&c, None, (0.5, 0.0), -0.5);
    expect(&c, None, (0.0, -0.25), -0.75);
    expect(&c, None, (1.0, 0.0), 0.0);
    // Leaving out the second quadrant [-1, 0] x [0, 1].
    expect(&c, Some(1), (0.0, 0.0), 0.0);
    expect(&c, Some(1), (-0.5, 0.0), 0.0);
    expect(&c, Some(1), (0.0, 0.5), 0.0);
    expect(&c, Some(1), (0.5, 0.0), -0.5);
    expect(&c, Some(1), (-0.5, 0.25), 0.25);
    // A pinwheel of four 1.5 x 0.7 rectangles about a shared corner: each abuts the next along
    // its short edge, the rest of the long edge is boundary.
    let rect = Arc::new(
        Polygon::new(vec![
            Point2::new(0.0, -0.7),
            Point2::new(1.5, -0.7),
            Point2::new(1.5, 0.0),
            Point2::new(0.0, 0.0),
        ])
        .unwrap(),
    );
    let c = Composite::new(
        (0..4)
            .map(|k| Member {
                polygon: rect.clone(),
                pose: Pose::new(0.0, 0.0, FRAC_PI_2 * k as f64),
                owner: 0,
            })
            .collect(),
    );
    expect(&c, None, (0.0, 0.0), -0.7);
    expect(&c, None, (0.5, 0.0), -0.2);
    expect(&c, None, (1.0, 0.0), 0.0);
    expect(&c, None, (0.0, 1.0), 0.0);
    expect(&c, None, (1.0, 1e-3), 1e-3);
    // Three turns of 30 degrees: the union is a fan whose apex is on its boundary.
    let poses: Vec<Pose> = (0..3)
        .map(|k| Pose::new(0.0, 0.0, FRAC_PI_2 / 3.0 * k as f64))
        .collect();
    let c = composite(&poses);
    expect(&c, None, (0.0, 0.0), 0.0);
    expect(&c, None, (0.5, 0.0), 0.0);
    expect(&c, None, (0.5, 1e-4), -1e-4);
    expect(&c, None, (0.5, -1e-4), 1e-4);
}
