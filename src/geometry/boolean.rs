//! Boolean operations on polygons (union of many, difference) through `i_overlay`.
//!
//! Results are [`Region`]s: an outer loop (counter-clockwise) with any number of holes
//! (clockwise); a result may have several regions. Inputs are normalized to counter-clockwise
//! before the union so that the non-zero fill rule means "covered by at least one input"
//! (a clockwise input would count -1 and cancel an overlapping counter-clockwise one).
//! `i_overlay` snaps to an integer grid fitted to the inputs' bounds (`i64` engine here), so
//! vertices are exact to about `1e-12` of the bounding size. Output loops are cleaned of the
//! snapping's by-products below `2 RESOLUTION` of the loop's size (duplicate and collinear
//! vertices, zero-width spikes), so that `Polygon::new` accepts a loop that is simple.

use crate::geometry::polygon::{cross, signed_area2, RESOLUTION};
use crate::geometry::{Polygon, Pose};
use i_overlay::core::fill_rule::FillRule;
use i_overlay::core::overlay_rule::OverlayRule;
use i_overlay::float::simplify::SimplifyShape;
use i_overlay::float::single::SingleFloatOverlay;
use nalgebra::Point2;

/// A connected planar region: an outer boundary loop and the holes inside it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Region {
    /// The outer boundary, counter-clockwise, no repeated closing vertex.
    pub outer: Vec<Point2<f64>>,
    /// The holes, each clockwise, no repeated closing vertex.
    pub holes: Vec<Vec<Point2<f64>>>,
}

impl Region {
    /// The enclosed area: the outer loop's minus the holes'.
    pub fn area(&self) -> f64 {
        0.5 * (signed_area2(&self.outer) + self.holes.iter().map(|h| signed_area2(h)).sum::<f64>())
    }

    /// True when `p` lies inside the outer loop and in no hole (boundary points: either).
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        inside(p, &self.outer) && !self.holes.iter().any(|h| inside(p, h))
    }

    /// Every loop (outer first, then holes) as closed polylines.
    pub fn loops(&self) -> impl Iterator<Item = &[Point2<f64>]> {
        std::iter::once(self.outer.as_slice()).chain(self.holes.iter().map(|h| h.as_slice()))
    }
}

/// The total area of a set of disjoint regions.
pub fn total_area(regions: &[Region]) -> f64 {
    regions.iter().map(Region::area).sum()
}

/// True when `p` lies in one of `regions`.
pub fn regions_contain(regions: &[Region], p: &Point2<f64>) -> bool {
    regions.iter().any(|r| r.contains(p))
}

/// The union of closed loops given in either orientation (each loop a simple polygon's vertex
/// list, no repeated closing vertex). Loops with fewer than 3 vertices or zero area are ignored.
pub fn union(loops: &[Vec<Point2<f64>>]) -> Vec<Region> {
    let contours: Vec<Vec<[f64; 2]>> = loops.iter().filter_map(|l| ccw_contour(l)).collect();
    if contours.is_empty() {
        return Vec::new();
    }
    from_shapes(contours.simplify_shape_as::<i64>(FillRule::NonZero))
}

/// The union of polygons, each mapped into a common frame by its pose.
pub fn union_posed<'a>(polygons: impl IntoIterator<Item = (&'a Polygon, Pose)>) -> Vec<Region> {
    let loops: Vec<Vec<Point2<f64>>> = polygons
        .into_iter()
        .map(|(poly, pose)| {
            poly.vertices()
                .iter()
                .map(|v| pose.transform_point(v))
                .collect()
        })
        .collect();
    union(&loops)
}

/// `subject` minus `clip`: the points of some subject region that are in no clip region.
pub fn difference(subject: &[Region], clip: &[Region]) -> Vec<Region> {
    let subj = to_shapes(subject);
    if subj.is_empty() {
        return Vec::new();
    }
    let clip = to_shapes(clip);
    if clip.is_empty() {
        return from_shapes(subj.simplify_shape_as::<i64>(FillRule::NonZero));
    }
    from_shapes(subj.overlay_as::<i64>(&clip, OverlayRule::Difference, FillRule::NonZero))
}

/// The union of sets of regions (each set may overlap the others).
pub(crate) fn union_regions(regions: &[Region]) -> Vec<Region> {
    let shapes = to_shapes(regions);
    if shapes.is_empty() {
        return Vec::new();
    }
    from_shapes(shapes.simplify_shape_as::<i64>(FillRule::NonZero))
}

fn inside(p: &Point2<f64>, verts: &[Point2<f64>]) -> bool {
    crate::geometry::polygon::winds_around(verts, p)
}

/// A vertex of the closed loop that a cleaning may drop: its triangle with its neighbours has a
/// height (over its longest side) below `tol` (a duplicate, a collinear vertex or the tip of a
/// zero-width spike) and an area within `RESOLUTION` of the loop's area, so that dropping it
/// changes the region by nothing measurable (fuzz findings 8 and 10: flat but long vertices of
/// valid slivers and long sweeps span real area).
pub(crate) fn removable_vertex(l: &[Point2<f64>], tol: f64) -> Option<usize> {
    let n = l.len();
    let area_tol = RESOLUTION * (0.5 * signed_area2(l)).abs();
    (0..n).find(|&i| {
        let (a, b, c) = (l[(i + n - 1) % n], l[i], l[(i + 1) % n]);
        let twice_area = cross(&(b - a), &(c - a)).abs();
        let longest = (b - a).norm().max((c - b).norm()).max((c - a).norm());
        let flat = longest == 0.0 || twice_area < tol * longest;
        flat && 0.5 * twice_area <= area_tol
    })
}

/// Drops the removable vertices ([`removable_vertex`]) flatter than twice `Polygon::new`'s
/// resolution: the snapping's by-products (duplicates, collinear vertices, zero-width spikes)
/// span no area, while the tip of a thin but valid sliver does (fuzz finding 8: a 148-long,
/// 1e-7-wide quadrilateral that `Polygon::new` accepts was cleaned away vertex by vertex).
fn clean_loop(mut l: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    if l.len() < 3 {
        return l;
    }
    let b = crate::geometry::bvh::Aabb::of_points(&l);
    let tol = 2.0 * RESOLUTION * (b.hi - b.lo).norm();
    while l.len() >= 3 {
        match removable_vertex(&l, tol) {
            Some(i) => {
                l.remove(i);
            }
            None => break,
        }
    }
    l
}

fn ccw_contour(l: &[Point2<f64>]) -> Option<Vec<[f64; 2]>> {
    if l.len() < 3 || l.iter().any(|p| !p.x.is_finite() || !p.y.is_finite()) {
        return None;
    }
    let a2 = signed_area2(l);
    if a2 == 0.0 {
        return None;
    }
    let mut c: Vec<[f64; 2]> = l.iter().map(|p| [p.x, p.y]).collect();
    if a2 < 0.0 {
        c.reverse();
    }
    Some(c)
}

fn to_shapes(regions: &[Region]) -> Vec<Vec<Vec<[f64; 2]>>> {
    regions
        .iter()
        .filter_map(|r| {
            let outer = ccw_contour(&r.outer)?;
            let mut shape = vec![outer];
            for h in &r.holes {
                if let Some(mut c) = ccw_contour(h) {
                    c.reverse(); // holes clockwise
                    shape.push(c);
                }
            }
            Some(shape)
        })
        .collect()
}

fn from_shapes(shapes: Vec<Vec<Vec<[f64; 2]>>>) -> Vec<Region> {
    shapes
        .into_iter()
        .filter_map(|shape| {
            let mut loops = shape.into_iter().map(|c| {
                c.into_iter()
                    .map(|p| Point2::new(p[0], p[1]))
                    .collect::<Vec<_>>()
            });
            let outer = clean_loop(loops.next()?);
            let holes = loops.map(clean_loop).filter(|h| h.len() >= 3).collect();
            (outer.len() >= 3).then_some(Region { outer, holes })
        })
        .collect()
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
    fn union_of_overlapping_squares_and_orientation() {
        let mut cw = square(0.5, 0.5, 1.0);
        cw.reverse();
        let u = union(&[square(0.0, 0.0, 1.0), cw]);
        assert_eq!(u.len(), 1);
        assert!((total_area(&u) - 1.75).abs() < 1e-9);
        assert!(signed_area2(&u[0].outer) > 0.0);
    }

    #[test]
    fn difference_makes_a_hole() {
        let big = union(&[square(0.0, 0.0, 4.0)]);
        let small = union(&[square(1.0, 1.0, 1.0)]);
        let d = difference(&big, &small);
        assert_eq!(d.len(), 1);
        assert_eq!(d[0].holes.len(), 1);
        assert!(signed_area2(&d[0].holes[0]) < 0.0);
        assert!((total_area(&d) - 15.0).abs() < 1e-9);
        assert!(!regions_contain(&d, &Point2::new(1.5, 1.5)));
        assert!(regions_contain(&d, &Point2::new(3.0, 3.0)));
    }
}
