//! Polygons swept along a straight line (thesis Sec. 3.3: the region an object covers in a
//! jaw's frame while the jaw closes; Sec. 3.5.3: keep-out trapezoids swept along the relative
//! motion of the jaws).
//!
//! The region swept by a polygon `P` translated by `s u`, `s` in `[0, d]`, is the Minkowski sum
//! of `P` with the segment `[0, d u]`; for any (also non-convex) `P` it equals the union of `P`,
//! `P + d u` and the parallelograms swept by each edge, computed with `i_overlay`.

use crate::geometry::boolean::{self, Region};
use crate::geometry::polygon::{segment_distance, signed_area2, RESOLUTION};
use crate::geometry::{Polygon, PolygonError};
use nalgebra::{Point2, Vector2};
use thiserror::Error;

/// Why a sweep could not be formed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SweepError {
    /// The direction or the distance is not finite, or the distance is negative.
    #[error("sweep direction and distance must be finite and the distance non-negative")]
    InvalidInput,
    /// The direction is the zero vector while the distance is positive.
    #[error("sweep direction is the zero vector")]
    ZeroDirection,
    /// The polygon's smallest feature (edge length, or distance of a vertex to an edge not
    /// incident to it) is below the numerical resolution of the swept region's bounds
    /// ([`RESOLUTION`] times the polygon's size plus the distance): the Boolean engine's grid
    /// would merge or drop it.
    #[error("the polygon's smallest feature {feature:e} is below the resolution {resolution:e} of its sweep")]
    BelowResolution {
        /// The polygon's smallest feature.
        feature: f64,
        /// `RESOLUTION * (size + distance)`.
        resolution: f64,
    },
    /// The union's outer boundary did not form a simple polygon (should not happen for valid
    /// input; reported rather than hidden).
    #[error("swept outline is not a simple polygon: {0}")]
    Outline(#[from] PolygonError),
}

/// The region swept by `polygon` translated along `direction` (any length; normalized here) by
/// `distance`, with any holes the sweep encloses.
///
/// # Errors
/// [`SweepError::InvalidInput`] for non-finite input or a negative distance,
/// [`SweepError::ZeroDirection`] for a zero direction with a positive distance,
/// [`SweepError::BelowResolution`] when a feature of the polygon is below the resolution of the
/// sweep's bounds.
pub fn sweep_region(
    polygon: &Polygon,
    direction: &Vector2<f64>,
    distance: f64,
) -> Result<Vec<Region>, SweepError> {
    if !distance.is_finite()
        || distance < 0.0
        || !direction.x.is_finite()
        || !direction.y.is_finite()
    {
        return Err(SweepError::InvalidInput);
    }
    if distance == 0.0 {
        // The polygon itself, exactly: through the Boolean engine's grid a sliver that
        // `Polygon::new` accepts can snap to nothing (fuzz finding 7).
        return Ok(vec![Region {
            outer: polygon.vertices().to_vec(),
            holes: Vec::new(),
        }]);
    }
    let norm = direction.norm();
    if norm == 0.0 {
        return Err(SweepError::ZeroDirection);
    }
    let (lo, hi) = polygon.bounds();
    let resolution = RESOLUTION * ((hi - lo).norm() + distance);
    let feature = polygon.feature_size();
    if feature.is_nan() || feature < resolution {
        return Err(SweepError::BelowResolution {
            feature,
            resolution,
        });
    }
    let shift = direction * (distance / norm);
    let verts = polygon.vertices();
    let mut loops = Vec::with_capacity(verts.len() + 2);
    loops.push(verts.to_vec());
    loops.push(verts.iter().map(|v| v + shift).collect());
    for e in 0..verts.len() {
        let (a, b) = polygon.edge(e);
        // Edges parallel to the sweep sweep no area; `boolean::union` drops zero-area loops and
        // orients the rest counter-clockwise.
        loops.push(vec![a, b, b + shift, a + shift]);
    }
    Ok(boolean::union(&loops))
}

/// The outline of the region swept by `polygon` along `direction` by `distance`, as a polygon.
///
/// Holes that the sweep encloses (possible for non-convex polygons) are filled: a contact point
/// or effector material inside such a hole would be enclosed by the moving object and could not
/// connect to the rest of the effector, so the filled outline is the right keep-out shape. Use
/// [`sweep_region`] for the exact region with holes.
///
/// # Errors
/// As [`sweep_region`]; [`SweepError::Outline`] if the outline is not simple.
pub fn sweep(
    polygon: &Polygon,
    direction: &Vector2<f64>,
    distance: f64,
) -> Result<Polygon, SweepError> {
    let regions = sweep_region(polygon, direction, distance)?;
    if distance == 0.0 {
        return Ok(polygon.clone());
    }
    // The swept region is connected (a connected set translated along a segment), so one region;
    // take the largest defensively.
    let outer: Vec<Point2<f64>> = regions
        .into_iter()
        .max_by(|a, b| a.area().total_cmp(&b.area()))
        .map(|r| r.outer)
        .unwrap_or_default();
    Ok(Polygon::new(clean_outline(outer))?)
}

/// Makes the union's outer loop (counter-clockwise) a simple polygon at the resolution
/// `Polygon::new` checks: the grid snapping of the Boolean engine can leave zero-width spikes
/// (an edge folding back on the previous one), collinear vertices, and points where the loop
/// touches itself (a vertex on another edge: a hole pinched shut, or two lobes meeting at a
/// point). Spikes and near-collinear vertices are dropped (the triangle they span is below the
/// resolution); at a touching vertex the loop is split in two, clockwise parts (pinched holes,
/// which `sweep` fills anyway) are dropped and the larger counter-clockwise part is kept.
fn clean_outline(mut outline: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    // Four times `Polygon::new`'s tolerance, so that what is kept passes it.
    let scale = |l: &[Point2<f64>]| {
        let b = crate::geometry::bvh::Aabb::of_points(l);
        (b.hi - b.lo).norm()
    };
    let tol = 4.0 * RESOLUTION * scale(&outline);
    // Each pass removes a vertex or splits off part of the loop, so the loop terminates.
    loop {
        let n = outline.len();
        if n < 3 {
            return outline;
        }
        if let Some(i) = boolean::removable_vertex(&outline, tol) {
            outline.remove(i);
            continue;
        }
        // A vertex touching an edge not incident to it: split the loop there.
        let touch = (0..n).find_map(|i| {
            (0..n)
                .filter(|&e| e != i && (e + 1) % n != i)
                .find(|&e| segment_distance(&outline[i], &outline[e], &outline[(e + 1) % n]) < tol)
                .map(|e| (i, e))
        });
        let Some((i, e)) = touch else {
            return outline;
        };
        // Part A: i, i+1, ..., e (closing along the touched edge back to i); part B: i, e+1,
        // ..., i-1.
        let a: Vec<Point2<f64>> = (0..=(e + n - i) % n)
            .map(|k| outline[(i + k) % n])
            .collect();
        let b: Vec<Point2<f64>> = std::iter::once(outline[i])
            .chain((1..(i + n - e) % n).map(|k| outline[(e + k) % n]))
            .collect();
        outline = if signed_area2(&a) >= signed_area2(&b) {
            a
        } else {
            b
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_swept_diagonally() {
        let sq = Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap();
        let s = sweep(&sq, &Vector2::new(1.0, 1.0), 2f64.sqrt()).unwrap();
        // Minkowski sum of the unit square with the segment to (1, 1): 1 + 2 * 1 = 3.
        assert!((s.area() - 3.0).abs() < 1e-9, "{}", s.area());
        assert_eq!(
            sweep(&sq, &Vector2::zeros(), 1.0),
            Err(SweepError::ZeroDirection)
        );
        assert_eq!(
            sweep(&sq, &Vector2::x(), -1.0),
            Err(SweepError::InvalidInput)
        );
        assert!((sweep(&sq, &Vector2::x(), 0.0).unwrap().area() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn outline_cleanup_drops_spikes_and_splits_touching_loops() {
        let pts = |v: &[[f64; 2]]| {
            v.iter()
                .map(|p| Point2::new(p[0], p[1]))
                .collect::<Vec<_>>()
        };
        // A unit square with a zero-width spike out of its top edge and a collinear vertex.
        let spiky = pts(&[
            [0., 0.],
            [0.5, 0.],
            [1., 0.],
            [1., 1.],
            [0.5, 1.],
            [0.5, 2.],
            [0.5, 1.],
            [0., 1.],
        ]);
        let p = Polygon::new(clean_outline(spiky)).unwrap();
        assert_eq!(p.len(), 4);
        assert!((p.area() - 1.0).abs() < 1e-12);
        // Two squares touching at (1, 1) in one loop: the larger is kept.
        let touching = pts(&[
            [0., 0.],
            [1., 0.],
            [1., 1.],
            [3., 1.],
            [3., 3.],
            [1., 3.],
            [1., 1.],
            [0., 1.],
        ]);
        let p = Polygon::new(clean_outline(touching)).unwrap();
        assert!((p.area() - 4.0).abs() < 1e-12, "{}", p.area());
    }

    #[test]
    fn refuses_a_polygon_below_the_sweep_resolution() {
        let tiny = Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1e-12, 0.0),
            Point2::new(0.0, 1e-12),
        ])
        .unwrap();
        assert!(matches!(
            sweep(&tiny, &Vector2::x(), 1.0),
            Err(SweepError::BelowResolution { .. })
        ));
        assert!(sweep(&tiny, &Vector2::x(), 1e-11).is_ok());
    }
}
