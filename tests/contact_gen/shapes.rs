//! The generated objects: rectangles, regular n-gons, random convex polygons and non-convex L
//! and T shapes, posed at random in their own frame and scaled; and the places on them where
//! a contact can sit with the whole object on one side of the contact tangent (an edge of the
//! convex hull, or a hull vertex with a supporting direction).

use std::f64::consts::PI;

use effopt::geometry::polygon::cross;
use effopt::geometry::{Polygon, Pose};
use nalgebra::{Point2, Vector2};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// The kinds of generated object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShapeKind {
    Rectangle,
    RegularPolygon,
    RandomConvex,
    LShape,
    TShape,
}

impl ShapeKind {
    pub const ALL: [ShapeKind; 5] = [
        ShapeKind::Rectangle,
        ShapeKind::RegularPolygon,
        ShapeKind::RandomConvex,
        ShapeKind::LShape,
        ShapeKind::TShape,
    ];

    pub fn is_convex(self) -> bool {
        !matches!(self, ShapeKind::LShape | ShapeKind::TShape)
    }
}

/// A random object of `kind`, about `scale` across, in a random pose of its own frame.
pub fn object(rng: &mut ChaCha8Rng, kind: ShapeKind, scale: f64) -> Polygon {
    let raw: Vec<Point2<f64>> = match kind {
        ShapeKind::Rectangle => {
            let (w, h) = (rng.random_range(0.4..1.5), rng.random_range(0.4..1.5));
            vec![
                Point2::new(-w / 2.0, -h / 2.0),
                Point2::new(w / 2.0, -h / 2.0),
                Point2::new(w / 2.0, h / 2.0),
                Point2::new(-w / 2.0, h / 2.0),
            ]
        }
        ShapeKind::RegularPolygon => {
            let n = rng.random_range(3..=12);
            let r = rng.random_range(0.4..0.9);
            (0..n)
                .map(|j| {
                    let a = 2.0 * PI * j as f64 / n as f64;
                    Point2::new(r * a.cos(), r * a.sin())
                })
                .collect()
        }
        ShapeKind::RandomConvex => {
            // Points on an ellipse are in convex position; a least angular gap keeps every
            // vertex well clear of the chord of its neighbours.
            let n = rng.random_range(4..=9);
            let (a, b) = (rng.random_range(0.4..0.9), rng.random_range(0.3..0.8));
            let slot = 2.0 * PI / n as f64;
            (0..n)
                .map(|j| {
                    let t = slot * (j as f64 + rng.random_range(0.0..0.6));
                    Point2::new(a * t.cos(), b * t.sin())
                })
                .collect()
        }
        ShapeKind::LShape => {
            let (a, b) = (rng.random_range(0.8..1.5), rng.random_range(0.8..1.5));
            let t = rng.random_range(0.25..0.5);
            vec![
                Point2::new(0.0, 0.0),
                Point2::new(a, 0.0),
                Point2::new(a, t),
                Point2::new(t, t),
                Point2::new(t, b),
                Point2::new(0.0, b),
            ]
        }
        ShapeKind::TShape => {
            let (w, h) = (rng.random_range(0.9..1.5), rng.random_range(0.8..1.4));
            let (s, t) = (rng.random_range(0.2..0.4), rng.random_range(0.2..0.4));
            vec![
                Point2::new(-s / 2.0, 0.0),
                Point2::new(s / 2.0, 0.0),
                Point2::new(s / 2.0, h - t),
                Point2::new(w / 2.0, h - t),
                Point2::new(w / 2.0, h),
                Point2::new(-w / 2.0, h),
                Point2::new(-w / 2.0, h - t),
                Point2::new(-s / 2.0, h - t),
            ]
        }
    };
    let frame = Pose::new(
        rng.random_range(-0.3..0.3),
        rng.random_range(-0.3..0.3),
        rng.random_range(-PI..PI),
    );
    let vertices = raw
        .iter()
        .map(|v| Point2::from(frame.transform_point(v).coords * scale))
        .collect();
    Polygon::new(vertices).expect("the generated shapes are simple")
}

/// A place on the object where a contact sees the whole object on its left: the contact point
/// and the unit direction `d` of the supporting line through it (the object's outward normal
/// there is `d` turned by -90 degrees).
#[derive(Debug, Clone, Copy)]
pub struct Support {
    pub point: Point2<f64>,
    pub direction: Vector2<f64>,
}

/// The edges of `polygon` on its convex hull (every vertex on the edge's left), as
/// `(start, end)`.
pub fn hull_edges(polygon: &Polygon) -> Vec<(Point2<f64>, Point2<f64>)> {
    let v = polygon.vertices();
    let size = bounds_diagonal(polygon);
    (0..v.len())
        .map(|e| polygon.edge(e))
        .filter(|(a, b)| {
            v.iter()
                .all(|p| cross(&((b - a) / (b - a).norm()), &(p - a)) >= -1e-12 * size)
        })
        .collect()
}

/// A hull vertex of `polygon` with a supporting direction between its two edges (a fraction
/// in `0.2..0.8` of the turn from the incoming to the outgoing edge), checked to leave every
/// vertex on its left; `None` if the draw found none.
pub fn hull_vertex(rng: &mut ChaCha8Rng, polygon: &Polygon) -> Option<Support> {
    let v = polygon.vertices();
    let n = v.len();
    let size = bounds_diagonal(polygon);
    for _ in 0..20 {
        let i = rng.random_range(0..n);
        let e_in = (v[i] - v[(i + n - 1) % n]).normalize();
        let e_out = (v[(i + 1) % n] - v[i]).normalize();
        let turn = cross(&e_in, &e_out).atan2(e_in.dot(&e_out));
        if turn <= 0.05 {
            continue; // reflex or flat: no supporting line turns from one edge to the other
        }
        let a = e_in.y.atan2(e_in.x) + turn * rng.random_range(0.2..0.8);
        let d = Vector2::new(a.cos(), a.sin());
        if v.iter().all(|p| cross(&d, &(p - v[i])) >= -1e-12 * size) {
            return Some(Support {
                point: v[i],
                direction: d,
            });
        }
    }
    None
}

/// The bounding box diagonal.
pub fn bounds_diagonal(polygon: &Polygon) -> f64 {
    let (lo, hi) = polygon.bounds();
    (hi - lo).norm()
}
