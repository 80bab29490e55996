//! Polygons from the file (canonical vertex lists and the named-shape shorthands), and the
//! contact checks of thesis Sec. 2.1.1 against a polygon's boundary.

use nalgebra::{Point2, Vector2};
use std::f64::consts::TAU;

use super::Ctx;
use crate::geometry::polygon::cross;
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

/// The point of the boundary (edges as written) nearest to `p`: edge, t and the point.
fn nearest_on_edges(written: &[Point2<f64>], p: &Point2<f64>) -> (usize, f64, Point2<f64>) {
    let n = written.len();
    let mut best = (f64::INFINITY, 0, 0.0, written[0]);
    for e in 0..n {
        let (a, b) = (written[e], written[(e + 1) % n]);
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        let q = a + ab * t;
        let d = (p - q).norm_squared();
        if d < best.0 {
            best = (d, e, t, q);
        }
    }
    (best.1, best.2, best.3)
}

/// A position along an edge with six decimals, trailing zeros removed (`0.3`, `0.428571`).
fn short(t: f64) -> String {
    let s = format!("{t:.6}");
    let s = s.trim_end_matches('0');
    s.strip_suffix('.')
        .map_or(s.to_owned(), |i| format!("{i}.0"))
}

fn distance2_to_segment(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm_squared()
}

/// The contact checks of thesis Sec. 2.1.1 for a contact at `point` (object frame) with unit
/// tangent `tangent`:
/// - the point lies on the boundary, within `boundary_rel` times the diagonal of the polygon's
///   bounding box;
/// - away from a vertex (farther than that tolerance), the tangent is along the edge
///   (`|sin angle| <= tangent_angle`);
/// - at a vertex, neither the tangent nor its antiparallel direction points strictly into
///   the object (by more than `tangent_angle`): at a convex vertex a tangent along either edge
///   or outside the object is allowed; at a reflex vertex no tangent is possible (one of the
///   two senses always points inside).
#[allow(clippy::too_many_arguments)] // the paths and names are only for the messages
pub(super) fn check_contact(
    poly: &Polygon,
    written: &[Point2<f64>],
    point: &Point2<f64>,
    tangent: &Vector2<f64>,
    tol: &crate::io::Tolerances,
    point_path: &FieldPath,
    tangent_path: &FieldPath,
    object_name: &str,
) -> Result<(), Issue> {
    let (lo, hi) = poly.bounds();
    let size = (hi - lo).norm();
    let eps = tol.boundary_rel * size;
    let v = poly.vertices();
    let n = v.len();
    let (mut best, mut edge) = (f64::INFINITY, 0);
    for e in 0..n {
        let d2 = distance2_to_segment(point, &v[e], &v[(e + 1) % n]);
        if d2 < best {
            best = d2;
            edge = e;
        }
    }
    let best = best.sqrt();
    if best > eps {
        let (e, t, near) = nearest_on_edges(written, point);
        let (a, b) = (written[e], written[(e + 1) % written.len()]);
        let reverse = if tangent.dot(&(b - a)) < 0.0 {
            ", reverse = true"
        } else {
            ""
        };
        return Err(Issue::new(
            point_path,
            format!(
                "the contact point [{}, {}] is {best:.3e} away from the boundary of \
                 {object_name}, whose nearest point [{}, {}] is on edge {e} at t = {}",
                point.x,
                point.y,
                near.x,
                near.y,
                short(t)
            ),
            format!(
                "a point on the object's boundary, in the object frame (tolerance {eps:.1e} = \
                 {:.0e} x the object's size), e.g. the contact {{ edge = {e}, t = {}{reverse} }} \
                 (its tangent is the edge's direction, vertex {e} to the next)",
                tol.boundary_rel,
                short(t)
            ),
        ));
    }
    let near_vertex = (0..n)
        .map(|i| ((point - v[i]).norm(), i))
        .filter(|(d, _)| *d <= eps)
        .min_by(|a, b| a.0.total_cmp(&b.0));
    match near_vertex {
        None => {
            let dir = (v[(edge + 1) % n] - v[edge]).normalize();
            let sin = cross(&dir, tangent).abs();
            if sin > tol.tangent_angle {
                return Err(Issue::new(
                    tangent_path,
                    format!(
                        "the tangent [{:.6}, {:.6}] is not along the object's edge at the contact \
                         point ({:.3e} rad off)",
                        tangent.x,
                        tangent.y,
                        sin.asin()
                    ),
                    format!(
                        "a tangent along the edge, [{:.6}, {:.6}] or its opposite (away from a \
                         vertex the tangent is colinear with the edge, thesis Sec. 2.1.1)",
                        dir.x, dir.y
                    ),
                ));
            }
        }
        Some((_, i)) => {
            let to_next = (v[(i + 1) % n] - v[i]).normalize();
            let to_prev = (v[(i + n - 1) % n] - v[i]).normalize();
            let convex = cross(&to_next, &to_prev) > 0.0;
            // Counter-clockwise storage: the interior is swept turning from `to_next` to
            // `to_prev` counter-clockwise.
            let inside = |u: &Vector2<f64>| {
                let a = cross(&to_next, u) > tol.tangent_angle;
                let b = cross(u, &to_prev) > tol.tangent_angle;
                if convex {
                    a && b
                } else {
                    a || b
                }
            };
            if inside(tangent) || inside(&-tangent) {
                return Err(Issue::new(
                    tangent_path,
                    format!(
                        "at the vertex [{}, {}] the tangent [{:.6}, {:.6}] or its opposite \
                         points into the object",
                        v[i].x, v[i].y, tangent.x, tangent.y
                    ),
                    "at a vertex contact, a tangent that, in both senses, stays outside the \
                     object or along one of the two edges (thesis Sec. 2.1.1)"
                        .to_owned(),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::Tolerances;

    fn square() -> Polygon {
        Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap()
    }

    fn check(p: [f64; 2], d: [f64; 2]) -> Result<(), Issue> {
        let r = FieldPath::root();
        let sq = square();
        check_contact(
            &sq,
            sq.vertices(),
            &Point2::new(p[0], p[1]),
            &unit(d).unwrap(),
            &Tolerances::default(),
            &r,
            &r,
            "the object",
        )
    }

    #[test]
    fn edge_contacts_need_edge_tangents() {
        assert!(check([0.5, 0.0], [1.0, 0.0]).is_ok());
        assert!(check([0.5, 0.0], [-1.0, 0.0]).is_ok());
        assert!(check([0.5, 0.0], [1.0, 0.1]).is_err());
        assert!(check([0.5, 0.1], [1.0, 0.0]).is_err());
    }

    #[test]
    fn vertex_contacts_must_not_point_inside() {
        assert!(check([1.0, 1.0], [1.0, -1.0]).is_ok());
        assert!(check([1.0, 1.0], [1.0, 0.0]).is_ok());
        assert!(check([1.0, 1.0], [0.0, 1.0]).is_ok());
        assert!(check([1.0, 1.0], [1.0, 1.0]).is_err());
        assert!(check([1.0, 1.0], [-1.0, -0.2]).is_err());
    }

    #[test]
    fn reflex_vertices_admit_no_tangent() {
        // An L shape, reflex vertex at (1, 1).
        let l = Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 2.0),
            Point2::new(0.0, 2.0),
        ])
        .unwrap();
        let r = FieldPath::root();
        let t = Tolerances::default();
        let at = Point2::new(1.0, 1.0);
        for (d, ok) in [
            ([1.0, 1.0], false),
            ([1.0, -1.0], false),
            ([1.0, 0.0], false),
        ] {
            let res = check_contact(&l, l.vertices(), &at, &unit(d).unwrap(), &t, &r, &r, "o");
            assert_eq!(res.is_ok(), ok, "{d:?}");
        }
    }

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
