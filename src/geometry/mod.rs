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
