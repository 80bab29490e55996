//! Small planar helpers the figures and exports need: posed polygons, signed distance to a
//! polygon, convex hulls, and booleans on loops built on `crate::geometry::boolean` (i_overlay).

use nalgebra::Point2;

use crate::geometry::boolean;
pub use crate::geometry::boolean::Region;
use crate::geometry::polygon::cross;
use crate::geometry::{Polygon, Pose};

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

pub use crate::geometry::polygon::{
    boundary_distance, segment_distance, signed_distance, winds_around,
};

/// The convex hull of `points`, counter-clockwise, collinear points dropped (Andrew's monotone
/// chain). Fewer than three distinct non-collinear points give a degenerate (short) list.
pub(crate) fn convex_hull(points: &[Point2<f64>]) -> Vec<Point2<f64>> {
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

/// The union of simple loops (each of either orientation).
pub fn union(loops: &[Vec<Point2<f64>>]) -> Vec<Region> {
    boolean::union(loops)
}

/// The union of the `add` loops minus the union of the `remove` loops.
pub fn difference(add: &[Vec<Point2<f64>>], remove: &[Vec<Point2<f64>>]) -> Vec<Region> {
    boolean::difference(&boolean::union(add), &boolean::union(remove))
}

/// The union of the `a` loops intersected with the union of the `b` loops
/// (`A - (A - B)`).
pub fn intersection(a: &[Vec<Point2<f64>>], b: &[Vec<Point2<f64>>]) -> Vec<Region> {
    let ua = boolean::union(a);
    boolean::difference(&ua, &boolean::difference(&ua, &boolean::union(b)))
}

/// The loop without vertices closer than `eps` to the previously kept one (the first vertex
/// is also compared with the last kept). Loops that drop below 3 vertices come back short.
pub fn clean_loop(l: &[Point2<f64>], eps: f64) -> Vec<Point2<f64>> {
    let mut out: Vec<Point2<f64>> = Vec::with_capacity(l.len());
    for p in l {
        if out.last().is_none_or(|q| (p - q).norm() > eps) {
            out.push(*p);
        }
    }
    while out.len() > 1 && (out[0] - out[out.len() - 1]).norm() <= eps {
        out.pop();
    }
    out
}

/// The region with every loop cleaned by [`clean_loop`]; holes left with fewer than 3
/// vertices are dropped, and `None` when the outer loop is.
pub(crate) fn clean_region(r: &Region, eps: f64) -> Option<Region> {
    let outer = clean_loop(&r.outer, eps);
    (outer.len() >= 3).then(|| Region {
        outer,
        holes: r
            .holes
            .iter()
            .map(|h| clean_loop(h, eps))
            .filter(|h| h.len() >= 3)
            .collect(),
    })
}

/// The part of the loop `l` inside the box `[lo, hi]` (Sutherland-Hodgman: clipped against
/// each side in turn, in floating point, no Boolean engine). A concave loop may come back with
/// zero-width bridges along the box's sides, which the booleans' non-zero fill ignores; an
/// empty result (fewer than 3 vertices) means the loop misses the box.
///
/// Used before any Boolean operation so that a long obstacle (a wall, a floor) costs the
/// engine only the part near the figure, not its full length and the coarse grid its extent
/// would force.
pub(crate) fn clip_to_box(
    l: &[Point2<f64>],
    lo: &Point2<f64>,
    hi: &Point2<f64>,
) -> Vec<Point2<f64>> {
    // Each side: (axis, bound, keep the side where coordinate >= bound when `lower`).
    let sides = [
        (0, lo.x, true),
        (0, hi.x, false),
        (1, lo.y, true),
        (1, hi.y, false),
    ];
    let mut out: Vec<Point2<f64>> = l.to_vec();
    for (axis, bound, lower) in sides {
        if out.is_empty() {
            break;
        }
        let inside = |p: &Point2<f64>| {
            if lower {
                p[axis] >= bound
            } else {
                p[axis] <= bound
            }
        };
        let meet = |a: &Point2<f64>, b: &Point2<f64>| {
            let u = (bound - a[axis]) / (b[axis] - a[axis]);
            let mut q = a + (b - a) * u;
            q[axis] = bound;
            q
        };
        let input = std::mem::take(&mut out);
        for (j, b) in input.iter().enumerate() {
            let a = &input[(j + input.len() - 1) % input.len()];
            match (inside(a), inside(b)) {
                (true, true) => out.push(*b),
                (true, false) => out.push(meet(a, b)),
                (false, true) => {
                    out.push(meet(a, b));
                    out.push(*b);
                }
                (false, false) => {}
            }
        }
    }
    if out.len() < 3 {
        out.clear();
    }
    out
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
    use crate::geometry::polygon::signed_area2;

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
    fn clipping_to_a_box_keeps_the_inside_of_a_long_wall_and_drops_what_misses() {
        let wall = vec![
            Point2::new(0.0, -1e6),
            Point2::new(0.2, -1e6),
            Point2::new(0.2, 1e6),
            Point2::new(0.0, 1e6),
        ];
        let (lo, hi) = (Point2::new(-1.0, -1.0), Point2::new(1.0, 1.0));
        let c = clip_to_box(&wall, &lo, &hi);
        let area: f64 = union(std::slice::from_ref(&c))
            .iter()
            .map(Region::area)
            .sum();
        assert!((area - 0.4).abs() < 1e-12, "{area} {c:?}");
        assert!(c
            .iter()
            .all(|p| p.y.abs() <= 1.0 && p.x >= 0.0 && p.x <= 0.2));
        let far = vec![
            Point2::new(5.0, 5.0),
            Point2::new(6.0, 5.0),
            Point2::new(6.0, 6.0),
        ];
        assert!(clip_to_box(&far, &lo, &hi).is_empty());
        // A concave loop (a U) clipped through both arms: the area is still exact.
        let u = vec![
            Point2::new(-2.0, -2.0),
            Point2::new(2.0, -2.0),
            Point2::new(2.0, 2.0),
            Point2::new(0.5, 2.0),
            Point2::new(0.5, -0.5),
            Point2::new(-0.5, -0.5),
            Point2::new(-0.5, 2.0),
            Point2::new(-2.0, 2.0),
        ];
        let c = clip_to_box(&u, &lo, &hi);
        let area: f64 = union(&[c]).iter().map(Region::area).sum();
        // The box (4) minus the U's notch inside it (1 x 1.5).
        assert!((area - (4.0 - 1.5)).abs() < 1e-9, "{area}");
    }

    #[test]
    fn intersection_of_overlapping_squares() {
        let r = intersection(&[square(0.0, 0.0, 2.0)], &[square(1.0, 1.0, 2.0)]);
        assert_eq!(r.len(), 1);
        assert!((r[0].area() - 1.0).abs() < 1e-6);
    }
}
