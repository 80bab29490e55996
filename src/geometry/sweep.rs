//! Polygons swept along a straight line (thesis Sec. 3.3: the region an object covers in a
//! jaw's frame while the jaw closes; Sec. 3.5.3: keep-out trapezoids swept along the relative
//! motion of the jaws).
//!
//! The region swept by a polygon `P` translated by `s u`, `s` in `[0, d]`, is the Minkowski sum
//! of `P` with the segment `[0, d u]`; for any (also non-convex) `P` it equals the union of `P`,
//! `P + d u` and the parallelograms swept by each edge, computed with `i_overlay`.

use crate::geometry::boolean::{self, Region};
use crate::geometry::{Polygon, PolygonError};
use nalgebra::{Point2, Vector2};
use thiserror::Error;

/// Why a sweep could not be formed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SweepError {
    /// The direction or the distance is not finite, or the distance is negative.
    #[error("sweep direction and distance must be finite and the distance non-negative")]
    InvalidInput,
    /// The direction is the zero vector while the distance is positive.
    #[error("sweep direction is the zero vector")]
    ZeroDirection,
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
/// [`SweepError::ZeroDirection`] for a zero direction with a positive distance.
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
        return Ok(boolean::union(&[polygon.vertices().to_vec()]));
    }
    let norm = direction.norm();
    if norm == 0.0 {
        return Err(SweepError::ZeroDirection);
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
    // The swept region is connected (a connected set translated along a segment), so one region;
    // take the largest defensively.
    let outer: Vec<Point2<f64>> = regions
        .into_iter()
        .max_by(|a, b| a.area().total_cmp(&b.area()))
        .map(|r| r.outer)
        .unwrap_or_default();
    Ok(Polygon::new(outer)?)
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
}
