//! Triangulation (spade's constrained Delaunay triangulation) and extrusion to a closed,
//! consistently oriented triangle mesh, written as binary STL.
//!
//! The side walls are built from the triangulation's own boundary edges (edges of kept
//! triangles whose neighbour is not kept), not from the input loops: if the triangulation
//! splits an input edge at a vertex lying on it, the walls split with it, so the mesh has no
//! T-junctions and every edge is shared by exactly two triangles.

use std::collections::HashSet;

use nalgebra::{Point2, Point3, Vector3};
use spade::handles::FixedVertexHandle;
use spade::{ConstrainedDelaunayTriangulation, Triangulation};

use super::super::geom::{clean_region, Region};
use super::super::profile::Profile;
use super::super::RenderError;

/// A triangle in 3D, vertices counter-clockwise seen from outside (its normal points out).
pub type Triangle3 = [Point3<f64>; 3];

/// Triangulates a region (holes allowed); the triangles are counter-clockwise and cover exactly
/// the region. Also returns the region's boundary edges `(a, b)`, oriented with the region on
/// their left.
///
/// # Errors
/// [`RenderError::Triangulation`] when a coordinate is not finite, or the loops cross each other.
#[allow(clippy::type_complexity)]
pub fn triangulate(
    region: &Region,
) -> Result<(Vec<[Point2<f64>; 3]>, Vec<(Point2<f64>, Point2<f64>)>), RenderError> {
    let mut cdt: ConstrainedDelaunayTriangulation<spade::Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    for l in region.loops() {
        let handles: Vec<FixedVertexHandle> = l
            .iter()
            .map(|p| cdt.insert(spade::Point2::new(p.x, p.y)))
            .collect::<Result<_, _>>()
            .map_err(|e| RenderError::Triangulation(format!("{e:?}")))?;
        for j in 0..handles.len() {
            let (a, b) = (handles[j], handles[(j + 1) % handles.len()]);
            if a == b {
                continue;
            }
            if cdt.try_add_constraint(a, b).is_empty() && !cdt.exists_constraint(a, b) {
                return Err(RenderError::Triangulation(
                    "boundary loops cross each other".to_string(),
                ));
            }
        }
    }
    let to_na = |p: spade::Point2<f64>| Point2::new(p.x, p.y);
    let kept: HashSet<usize> = cdt
        .inner_faces()
        .filter(|f| {
            let [a, b, c] = f.positions().map(to_na);
            let centroid = Point2::from((a.coords + b.coords + c.coords) / 3.0);
            region.contains(&centroid)
        })
        .map(|f| f.fix().index())
        .collect();
    let mut tris = Vec::new();
    let mut boundary = Vec::new();
    for f in cdt
        .inner_faces()
        .filter(|f| kept.contains(&f.fix().index()))
    {
        let [a, b, c] = f.positions().map(to_na);
        let ccw = (b - a).perp(&(c - a)) > 0.0;
        tris.push(if ccw { [a, b, c] } else { [a, c, b] });
        for e in f.adjacent_edges() {
            let other = e.rev().face();
            let inside = other
                .as_inner()
                .is_some_and(|g| kept.contains(&g.fix().index()));
            if !inside {
                let (p, q) = (to_na(e.from().position()), to_na(e.to().position()));
                boundary.push(if ccw { (p, q) } else { (q, p) });
            }
        }
    }
    Ok((tris, boundary))
}

/// Extrudes the profile from `z = 0` to `z = depth`: caps from [`triangulate`], side walls from
/// its boundary edges; all triangles wound counter-clockwise seen from outside. Vertices are
/// first rounded to `f32` (the STL precision) and coincident ones merged.
///
/// # Errors
/// [`RenderError::BadParameter`] for a non-positive depth; [`RenderError::Triangulation`] from
/// [`triangulate`].
pub fn extrude(profile: &Profile, depth: f64) -> Result<Vec<Triangle3>, RenderError> {
    if !(depth > 0.0 && depth.is_finite()) {
        return Err(RenderError::BadParameter {
            name: "depth",
            value: depth,
        });
    }
    let at = |p: &Point2<f64>, z: f64| Point3::new(p.x, p.y, z);
    let mut out = Vec::new();
    for region in &profile.regions {
        // Round to the f32 grid the file stores before triangulating, so that no triangle
        // collapses when written; vertices that merge are dropped.
        let rounded = Region {
            outer: to_f32_grid(&region.outer),
            holes: region.holes.iter().map(|h| to_f32_grid(h)).collect(),
        };
        let Some(rounded) = clean_region(&rounded, 0.0) else {
            continue;
        };
        let (tris, boundary) = triangulate(&rounded)?;
        for [a, b, c] in &tris {
            out.push([at(a, depth), at(b, depth), at(c, depth)]);
            out.push([at(a, 0.0), at(c, 0.0), at(b, 0.0)]);
        }
        for (a, b) in &boundary {
            // Outward is to the right of a -> b (the region is on the left).
            out.push([at(a, 0.0), at(b, 0.0), at(b, depth)]);
            out.push([at(a, 0.0), at(b, depth), at(a, depth)]);
        }
    }
    if out.is_empty() {
        return Err(RenderError::Triangulation(
            "the profile has no area".to_string(),
        ));
    }
    Ok(out)
}

fn to_f32_grid(l: &[Point2<f64>]) -> Vec<Point2<f64>> {
    l.iter()
        .map(|p| Point2::new(p.x as f32 as f64, p.y as f32 as f64))
        .collect()
}

/// The profile extruded by `depth` as a binary STL (80-byte header, `u32` count, 50 bytes per
/// triangle: unit normal, three vertices, `f32` little-endian, zero attribute).
///
/// # Errors
/// As [`extrude`].
pub fn stl_binary(profile: &Profile, depth: f64) -> Result<Vec<u8>, RenderError> {
    let tris = extrude(profile, depth)?;
    let mut bytes = Vec::with_capacity(84 + 50 * tris.len());
    let mut header = [0u8; 80];
    let tag = b"effopt effector profile, binary STL";
    header[..tag.len()].copy_from_slice(tag);
    bytes.extend_from_slice(&header);
    bytes.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in &tris {
        // The normal of the triangle as stored (f32 vertices), so that it agrees with the
        // file's own winding even for slivers.
        let v: [Vector3<f64>; 3] =
            t.map(|p| Vector3::new(p.x as f32 as f64, p.y as f32 as f64, p.z as f32 as f64));
        let nrm: Vector3<f64> = (v[1] - v[0]).cross(&(v[2] - v[0]));
        let nrm = nrm.try_normalize(0.0).unwrap_or_else(Vector3::zeros);
        for c in [nrm.x, nrm.y, nrm.z] {
            bytes.extend_from_slice(&(c as f32).to_le_bytes());
        }
        for p in &v {
            for c in [p.x, p.y, p.z] {
                bytes.extend_from_slice(&(c as f32).to_le_bytes());
            }
        }
        bytes.extend_from_slice(&0u16.to_le_bytes());
    }
    Ok(bytes)
}
