//! Polygons from the file (canonical vertex lists and the named-shape shorthands), and the
//! contact checks of thesis Sec. 2.1.1 against a polygon's boundary.

use nalgebra::{Point2, Vector2};
use std::f64::consts::TAU;

use super::Ctx;
use crate::geometry::{Polygon, PolygonError};
use crate::io::error::{FieldPath, Issue};
use crate::io::raw::{RawPolygon, RawShape};

/// The number of vertices a raw polygon stands for, after its own checks (a shorthand's numbers,
/// `Limits::max_vertices`); a `regular = n` shorthand is counted without generating it. This
/// is what the polygon adds to the `Limits::max_total_vertices` total, in the size pre-pass
/// (super::totals) and in [`vertices`].
pub(super) fn own_vertex_count(
    raw: &RawPolygon,
    path: &FieldPath,
    max: usize,
) -> Result<usize, Issue> {
    let n = match raw {
        RawPolygon::Vertices(v) => v.len(),
        RawPolygon::Shape(s) => {
            if let Some(r) = s.radius {
                positive(r, &path.key("radius"), "radius")?;
            }
            if let Some([w, h]) = s.rectangle {
                positive(w, &path.key("rectangle").index(0), "width")?;
                positive(h, &path.key("rectangle").index(1), "height")?;
            }
            shape_vertex_count(s, path, max)?
        }
    };
    if n > max {
        return Err(Issue::new(
            path,
            format!("the polygon has {n} vertices, more than the limit of {max}"),
            format!("at most {max} vertices (Limits::max_vertices)"),
        ));
    }
    Ok(n)
}

/// The refusal of a problem whose distinct polygons have more than `limit` vertices in all,
/// at the polygon (`path`) that takes the total over the limit.
pub(super) fn too_many_vertices_in_all(path: &FieldPath, limit: usize) -> Issue {
    Issue::new(
        path,
        format!("the problem's distinct polygons have more than {limit} vertices in all"),
        "fewer or simpler polygons (Limits::max_total_vertices); repeated step objects \
         can be left out to share the previous one",
    )
}

/// The vertices a raw polygon stands for, in the order written (shorthands: counter-clockwise,
/// vertex 0 first as documented), after the size limits.
fn vertices(
    raw: &RawPolygon,
    path: &FieldPath,
    ctx: &mut Ctx<'_>,
) -> Result<Vec<Point2<f64>>, Issue> {
    let n = own_vertex_count(raw, path, ctx.limits.max_vertices)?;
    // A backstop: the pre-pass (super::totals) has already refused a file over the total
    // before any polygon was validated, so this only fires if the two ever disagree.
    ctx.total_vertices += n;
    if ctx.total_vertices > ctx.limits.max_total_vertices {
        return Err(too_many_vertices_in_all(
            path,
            ctx.limits.max_total_vertices,
        ));
    }
    Ok(match raw {
        RawPolygon::Vertices(v) => v.iter().map(|p| Point2::new(p[0], p[1])).collect(),
        RawPolygon::Shape(s) => shape_vertices(s, n),
    })
}

fn positive(v: f64, path: &FieldPath, what: &str) -> Result<f64, Issue> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Issue::new(
            path,
            format!("{what} is {v}"),
            format!("a positive {what}"),
        ))
    }
}

fn shape_vertex_count(s: &RawShape, path: &FieldPath, max: usize) -> Result<usize, Issue> {
    match (s.regular, s.rectangle) {
        (Some(n), None) => {
            if s.radius.is_none() {
                return Err(Issue::new(
                    &path.key("radius"),
                    "a regular polygon needs a `radius`",
                    "`{ regular = n, radius = r }` (circumradius r > 0)",
                ));
            }
            if n < 3 || n as u64 > max as u64 {
                return Err(Issue::new(
                    &path.key("regular"),
                    format!("a regular polygon with {n} vertices"),
                    format!("a vertex count from 3 to {max}"),
                ));
            }
            Ok(n as usize)
        }
        (None, Some(_)) => {
            if s.radius.is_some() {
                return Err(Issue::new(
                    &path.key("radius"),
                    "`radius` does not apply to a rectangle",
                    "`{ rectangle = [width, height] }` without `radius`",
                ));
            }
            Ok(4)
        }
        (Some(_), Some(_)) => Err(Issue::new(
            path,
            "both `regular` and `rectangle` are given",
            "one shape: `{ regular = n, radius = r }` or `{ rectangle = [w, h] }`",
        )),
        (None, None) => Err(Issue::new(
            path,
            "the shape names no kind",
            "a vertex list [[x, y], ...], `{ regular = n, radius = r }` or \
             `{ rectangle = [w, h] }`",
        )),
    }
}

fn shape_vertices(s: &RawShape, n: usize) -> Vec<Point2<f64>> {
    let c = s.center.unwrap_or([0.0, 0.0]);
    let rot = s.rotation.unwrap_or(0.0);
    let local: Vec<Vector2<f64>> = match (s.regular, s.rectangle) {
        (Some(_), _) => {
            let r = s.radius.unwrap_or(1.0);
            (0..n)
                .map(|i| {
                    let a = rot + TAU * i as f64 / n as f64;
                    Vector2::new(r * a.cos(), r * a.sin())
                })
                .collect()
        }
        (_, Some([w, h])) => {
            let (sn, cs) = rot.sin_cos();
            [[-w, -h], [w, -h], [w, h], [-w, h]]
                .iter()
                .map(|p| {
                    let (x, y) = (0.5 * p[0], 0.5 * p[1]);
                    Vector2::new(cs * x - sn * y, sn * x + cs * y)
                })
                .collect()
        }
        _ => Vec::new(),
    };
    local
        .into_iter()
        .map(|v| Point2::new(c[0] + v.x, c[1] + v.y))
        .collect()
}

/// Validates a raw polygon (the shorthand's own numbers and the size limits first). Returns the
/// polygon and the vertices as written (edge indices of grasp contacts refer to that order).
pub(super) fn polygon(
    raw: &RawPolygon,
    path: &FieldPath,
    ctx: &mut Ctx<'_>,
) -> Result<(Polygon, Vec<Point2<f64>>), Issue> {
    let pts = vertices(raw, path, ctx)?;
    let vertex_path = |i: usize| match raw {
        RawPolygon::Vertices(_) => path.index(i),
        RawPolygon::Shape(_) => path.clone(),
    };
    let simple = "a simple polygon: at least 3 distinct [x, y] vertices in order around the \
                  boundary, non-zero area, no crossing edges, first vertex not repeated at the end";
    match Polygon::new(pts.clone()) {
        Ok(p) => Ok((p, pts)),
        Err(e) => Err(match e {
            PolygonError::TooFewVertices(n) => Issue::new(
                path,
                format!("the polygon has {n} vertices"),
                "at least 3 [x, y] vertices",
            ),
            PolygonError::NonFinite(i) => Issue::new(
                &vertex_path(i),
                format!("vertex {i} is not finite"),
                "finite coordinates",
            ),
            PolygonError::RepeatedVertex(i, j) => Issue::new(
                &vertex_path(j),
                format!("vertex {j} repeats vertex {i}"),
                simple,
            ),
            PolygonError::ZeroArea => Issue::new(path, "the polygon has zero area", simple),
            PolygonError::SelfIntersecting(i, j) => Issue::new(
                path,
                format!("edges {i} and {j} intersect (the polygon is not simple)"),
                simple,
            ),
        }),
    }
}

/// The unit vector along `v`, computed without overflow; `None` for a zero vector.
pub(super) fn unit(v: [f64; 2]) -> Option<Vector2<f64>> {
    let m = v[0].abs().max(v[1].abs());
    if m == 0.0 || !m.is_finite() {
        return None;
    }
    let s = Vector2::new(v[0] / m, v[1] / m);
    Some(s / s.norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_shorthand_is_counter_clockwise_from_the_rotation() {
        let s = RawShape {
            regular: Some(4),
            radius: Some(2.0),
            rectangle: None,
            center: Some([1.0, 0.0]),
            rotation: None,
        };
        let v = shape_vertices(&s, 4);
        assert!((v[0] - Point2::new(3.0, 0.0)).norm() < 1e-12);
        assert!((v[1] - Point2::new(1.0, 2.0)).norm() < 1e-12);
    }
}
