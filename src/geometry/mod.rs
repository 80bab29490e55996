//! Planar geometry: polygons, poses, unions, signed distance to composite shapes, sweeps.
//!
//! This module is a leaf: it knows nothing of optimization, problems or files.

pub mod boolean;
pub mod bvh;
pub mod composite;
pub mod polygon;
pub mod pose;
pub mod sweep;

pub use polygon::{Polygon, PolygonError};
pub use pose::{perp, rotation, Pose};

/// `v` rounded to the grid `2^-36` of the internal units (`contact::scale`, `grasp::scale`):
/// a problem and its copy in other units then give the same internal numbers, unless they
/// straddle a grid midpoint. Values too large for the grid to matter (above `2^16`) are kept.
pub(crate) fn snap_to_grid(v: f64) -> f64 {
    const GRID: f64 = (1u64 << 36) as f64;
    if v.abs() < 65536.0 {
        (v * GRID).round() / GRID
    } else {
        v
    }
}
