//! Small planar helpers the figures and exports need: posed polygons, signed distance to a
//! polygon, convex hulls, sweeps and boolean unions/differences.
//!
//! Booleans use i_overlay directly (the crate's geometry module wraps the same library; this
//! module keeps its own thin wrapper so that rendering does not depend on the NLP-facing
//! composite API). Inputs are contours of `[x, y]`; outputs are [`Region`]s (an outer boundary,
//! counter-clockwise, and its holes, clockwise).

use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::single::SingleFloatOverlay;
use nalgebra::{Point2, Vector2};

use crate::geometry::polygon::{cross, signed_area2};
use crate::geometry::{Polygon, Pose};

/// A connected planar region: one outer boundary (counter-clockwise) and its holes (clockwise).
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The outer boundary, counter-clockwise, first vertex not repeated.
    pub outer: Vec<Point2<f64>>,
    /// The holes, each clockwise.
    pub holes: Vec<Vec<Point2<f64>>>,
}

impl Region {
    /// The enclosed area: the outer boundary's minus the holes'.
    pub fn area(&self) -> f64 {
        0.5 * (signed_area2(&self.outer) + self.holes.iter().map(|h| signed_area2(h)).sum::<f64>())
    }

    /// Every boundary loop: the outer one first, then the holes.
    pub fn loops(&self) -> impl Iterator<Item = &Vec<Point2<f64>>> {
        std::iter::once(&self.outer).chain(self.holes.iter())
    }

    /// Whether `p` is inside (even-odd over all loops; boundary points may go either way).
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        self.loops().filter(|l| winds_around(l, p)).count() % 2 == 1
    }
}

/// The polygon's vertices mapped by `pose` (counter-clockwise order is kept: poses are rigid).
pub fn posed(polygon: &Polygon, pose: &Pose) -> Vec<Point2<f64>> {
    polygon
        .vertices()
        .iter()
        .map(|v| pose.transform_point(v))
        .collect()
}

/// Axis-aligned bounds of points: `None` when there are none.
pub fn bounds_of<'a>(
    points: impl IntoIterator<Item = &'a Point2<f64>>,
) -> Option<(Point2<f64>, Point2<f64>)> {
    let mut it = points.into_iter();
    let first = *it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| {
        (
            Point2::new(lo.x.min(p.x), lo.y.min(p.y)),
            Point2::new(hi.x.max(p.x), hi.y.max(p.y)),
        )
    }))
}

/// Whether the closed loop `l` winds around `p` an odd number of times (ray crossing test).
pub fn winds_around(l: &[Point2<f64>], p: &Point2<f64>) -> bool {
    let n = l.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (l[i], l[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if x > p.x {
                inside = !inside;
            }
        }
    }
    inside
}

/// The distance from `p` to the segment `ab`.
pub fn segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * s)).norm()
}

/// The distance from `p` to the boundary of the closed loop `l`.
pub fn boundary_distance(l: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let n = l.len();
    (0..n)
        .map(|i| segment_distance(p, &l[i], &l[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// The signed distance from `p` to the simple loop `l`: negative inside, positive outside.
pub fn signed_distance(l: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let d = boundary_distance(l, p);
    if winds_around(l, p) {
        -d
    } else {
        d
    }
}

/// The convex hull of `points`, counter-clockwise, collinear points dropped (Andrew's monotone
/// chain). Fewer than three distinct non-collinear points give a degenerate (short) list.
pub fn convex_hull(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
    let mut pts: Vec<Point2<f64>> = points.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let turn = |o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>| cross(&(a - o), &(b - o));
    let mut hull: Vec<Point2<f64>> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2<f64>>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && turn(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull
}

/// The sweep of the loop `l` along `direction * distance` (the Minkowski sum with that segment),
/// as contours whose union is the sweep: the loop, its translate, and one parallelogram per edge.
pub fn sweep_pieces(
    l: &[Point2<f64>],
    direction: &Vector2<f64>,
    distance: f64,
) -> Vec<Vec<Point2<f64>>> {
    let s = direction * distance;
    let n = l.len();
    let mut pieces = vec![l.to_vec(), l.iter().map(|p| p + s).collect::<Vec<_>>()];
    for i in 0..n {
        let (a, b) = (l[i], l[(i + 1) % n]);
        let quad = convex_hull(&[a, b, b + s, a + s]);
        if quad.len() >= 3 {
            pieces.push(quad);
        }
    }
    pieces
}

fn to_contours(loops: &[Vec<Point2<f64>>]) -> Vec<Vec<[f64; 2]>> {
    loops
        .iter()
        .filter(|l| l.len() >= 3)
        .map(|l| {
            // Orient every input loop counter-clockwise so that the non-zero rule unions them.
            let mut c: Vec<[f64; 2]> = l.iter().map(|p| [p.x, p.y]).collect();
            if signed_area2(l) < 0.0 {
                c.reverse();
            }
            c
        })
        .collect()
}

fn to_regions(shapes: Vec<Vec<Vec<[f64; 2]>>>) -> Vec<Region> {
    let mut regions: Vec<Region> = shapes
        .into_iter()
        .filter(|s| !s.is_empty())
        .map(|shape| {
            let mut loops = shape.into_iter().map(|c| {
                c.into_iter()
                    .map(|p| Point2::new(p[0], p[1]))
                    .collect::<Vec<_>>()
            });
            let mut outer = loops.next().unwrap_or_default();
            if signed_area2(&outer) < 0.0 {
                outer.reverse();
            }
            let holes = loops
                .filter(|h| h.len() >= 3)
                .map(|mut h| {
                    if signed_area2(&h) > 0.0 {
                        h.reverse();
                    }
                    h
                })
                .collect();
            Region { outer, holes }
        })
        .filter(|r| r.outer.len() >= 3)
        .collect();
    // Largest first, so that callers (and figures) see a deterministic order.
    regions.sort_by(|a, b| b.area().total_cmp(&a.area()));
    regions
}

/// The union of simple loops (each of either orientation).
pub fn union(loops: &[Vec<Point2<f64>>]) -> Vec<Region> {
    let subj = to_contours(loops);
    if subj.is_empty() {
        return Vec::new();
    }
    let empty: Vec<Vec<[f64; 2]>> = Vec::new();
    to_regions(subj.overlay(&empty, OverlayRule::Union, FillRule::NonZero))
}

/// The union of the `add` loops minus the union of the `remove` loops.
pub fn difference(add: &[Vec<Point2<f64>>], remove: &[Vec<Point2<f64>>]) -> Vec<Region> {
    let subj = to_contours(add);
    if subj.is_empty() {
        return Vec::new();
    }
    let clip = to_contours(remove);
    to_regions(subj.overlay(&clip, OverlayRule::Difference, FillRule::NonZero))
}

/// The union of the `a` loops intersected with the union of the `b` loops.
pub fn intersection(a: &[Vec<Point2<f64>>], b: &[Vec<Point2<f64>>]) -> Vec<Region> {
    let subj = to_contours(a);
    let clip = to_contours(b);
    if subj.is_empty() || clip.is_empty() {
        return Vec::new();
    }
    to_regions(subj.overlay(&clip, OverlayRule::Intersect, FillRule::NonZero))
}

/// The rectangle `[lo, hi]` as a counter-clockwise loop.
pub fn rectangle(lo: &Point2<f64>, hi: &Point2<f64>) -> Vec<Point2<f64>> {
    vec![
        Point2::new(lo.x, lo.y),
        Point2::new(hi.x, lo.y),
        Point2::new(hi.x, hi.y),
        Point2::new(lo.x, hi.y),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f64, y: f64, s: f64) -> Vec<Point2<f64>> {
        vec![
            Point2::new(x, y),
            Point2::new(x + s, y),
            Point2::new(x + s, y + s),
            Point2::new(x, y + s),
        ]
    }

    #[test]
    fn union_of_overlapping_squares_has_the_inclusion_exclusion_area() {
        let r = union(&[square(0.0, 0.0, 2.0), square(1.0, 1.0, 2.0)]);
        assert_eq!(r.len(), 1);
        assert!((r[0].area() - 7.0).abs() < 1e-6, "{}", r[0].area());
    }

    #[test]
    fn difference_makes_a_hole() {
        let r = difference(&[square(0.0, 0.0, 4.0)], &[square(1.0, 1.0, 1.0)]);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0].holes.len(), 1);
        assert!((r[0].area() - 15.0).abs() < 1e-6);
        assert!(!r[0].contains(&Point2::new(1.5, 1.5)));
        assert!(r[0].contains(&Point2::new(3.0, 3.0)));
    }

    #[test]
    fn signed_distance_sign_and_hull() {
        let s = square(0.0, 0.0, 2.0);
        assert!((signed_distance(&s, &Point2::new(1.0, 1.0)) + 1.0).abs() < 1e-12);
        assert!((signed_distance(&s, &Point2::new(3.0, 1.0)) - 1.0).abs() < 1e-12);
        let mut pts = s.clone();
        pts.push(Point2::new(1.0, 1.0));
        pts.push(Point2::new(1.0, 0.0));
        let h = convex_hull(&pts);
        assert_eq!(h.len(), 4);
        assert!(signed_area2(&h) > 0.0);
    }

    #[test]
    fn sweep_area_is_area_plus_width_times_distance() {
        let s = square(0.0, 0.0, 1.0);
        let r = union(&sweep_pieces(&s, &Vector2::new(1.0, 0.0), 2.0));
        assert_eq!(r.len(), 1);
        assert!((r[0].area() - 3.0).abs() < 1e-6);
    }
}
