//! The contact checks of thesis Sec. 2.1.1 against an object's boundary: the point on the
//! boundary, the tangent along the edge away from a vertex, and not into the object at one.

use nalgebra::{Point2, Vector2};

use crate::geometry::polygon::cross;
use crate::geometry::Polygon;
use crate::io::Tolerances;
use crate::problem::{FieldPath, ProblemError};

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
pub(crate) fn check_contact(
    poly: &Polygon,
    written: &[Point2<f64>],
    point: &Point2<f64>,
    tangent: &Vector2<f64>,
    tol: &Tolerances,
    point_path: &FieldPath,
    tangent_path: &FieldPath,
    object_name: &str,
) -> Result<(), ProblemError> {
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
        return Err(ProblemError::new(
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
                return Err(ProblemError::new(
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
            if !convex {
                return Err(ProblemError::new(
                    tangent_path,
                    format!(
                        "vertex {i} at [{}, {}] is reflex (concave): every tangent there, in one \
                         sense or the other, points into the object",
                        v[i].x, v[i].y
                    ),
                    "a contact at a convex vertex, or an edge contact on one of the two edges \
                     that meet at it (thesis Sec. 2.1.1)"
                        .to_owned(),
                ));
            }
            if inside(tangent) || inside(&-tangent) {
                return Err(ProblemError::new(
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

    fn unit(d: [f64; 2]) -> Option<Vector2<f64>> {
        Some(Vector2::new(d[0], d[1]).normalize())
    }

    fn square() -> Polygon {
        Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap()
    }

    fn check(p: [f64; 2], d: [f64; 2]) -> Result<(), ProblemError> {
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
            // The message names the cause (the vertex), not the tangent the user wrote.
            let message = res.unwrap_err().to_string();
            assert!(
                message.contains("vertex 3") && message.contains("reflex"),
                "{message}"
            );
        }
    }
}
