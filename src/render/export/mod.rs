//! Manufacturable exports of a [`Profile`](super::Profile): DXF (R12 ASCII, for laser or
//! water-jet cutting), an SVG outline (1 unit = 1 mm), and a binary STL extruded by a depth (for
//! 3D printing, as the thesis's experiment did, Sec. 2.6).
//!
//! The DXF and STL writers are small and written here: an R12 `POLYLINE` file is a few dozen
//! group codes and binary STL is a fixed record layout, so a crate would add dependencies
//! without removing any real code; both are checked by re-reading in tests/export.rs.
//! Triangulation uses spade's constrained Delaunay triangulation, which handles holes.

pub mod dxf;
pub mod outline;
pub mod stl;

pub use dxf::dxf;
pub use outline::svg_outline;
pub use stl::{extrude, stl_binary, triangulate, Triangle3};
