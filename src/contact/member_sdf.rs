//! The exact signed distance of one polygon (one member of the composite of Eq. (2.2)) with
//! its gradient and Hessian in the query point.
//!
//! `phi(q) = +-min_e dist(q, edge e)`, positive outside. Outside a convex polygon `phi` is C1
//! (its gradient turns continuously through each vertex region) and its Hessian is
//! `(I - n n^T) / d` in a vertex region and zero in an edge region; the same formulas hold
//! piecewise for non-convex polygons, whose distance has ridges only where two features are
//! equally near (the medial axis). The sign comes from an exact crossing-number test, so a
//! point inside the polygon is never reported outside.

use nalgebra::{Matrix2, Point2, Vector2};

use crate::geometry::Polygon;

/// `phi`, `d phi / d q` and `d^2 phi / d q^2` at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MemberSdf {
    pub value: f64,
    pub gradient: Vector2<f64>,
    pub hessian: Matrix2<f64>,
}

/// The signed distance of `q` (in the polygon's own frame) to `polygon`.
pub(crate) fn member_sdf(polygon: &Polygon, q: &Point2<f64>) -> MemberSdf {
    let v = polygon.vertices();
    let n = v.len();
    let mut best = f64::INFINITY;
    // The nearest feature: the edge index and the parameter of the closest point on it.
    let mut best_edge = 0;
    let mut best_t = 0.0;
    let mut inside = false;
    for e in 0..n {
        let a = v[e];
        let b = v[(e + 1) % n];
        let ab = b - a;
        let aq = q - a;
        let len2 = ab.norm_squared();
        let t = (aq.dot(&ab) / len2).clamp(0.0, 1.0);
        let d2 = (aq - t * ab).norm_squared();
        if d2 < best {
            best = d2;
            best_edge = e;
            best_t = t;
        }
        // Crossing number (half-open in y, so a vertex is counted once).
        if (a.y > q.y) != (b.y > q.y) {
            let x = a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if q.x < x {
                inside = !inside;
            }
        }
    }
    let sign = if inside { -1.0 } else { 1.0 };
    let d = best.sqrt();
    let a = v[best_edge];
    let b = v[(best_edge + 1) % n];
    let ab = b - a;
    // Outward normal of a counter-clockwise edge.
    let normal = Vector2::new(ab.y, -ab.x) / ab.norm();
    let scale = ab.norm().max(1.0);
    let at_vertex = best_t <= 0.0 || best_t >= 1.0;
    if !at_vertex || d <= 1e-12 * scale {
        // Edge region (phi is affine there), or a point on the boundary, where the outward
        // normal of the nearest edge (at a vertex: the bisector of its two edges) is used.
        let g = if at_vertex {
            let (prev, next) = if best_t <= 0.0 {
                (v[(best_edge + n - 1) % n], best_edge)
            } else {
                (a, (best_edge + 1) % n)
            };
            let c = v[next];
            let e1 = c - prev;
            let e2 = v[(next + 1) % n] - c;
            let n1 = Vector2::new(e1.y, -e1.x) / e1.norm();
            let n2 = Vector2::new(e2.y, -e2.x) / e2.norm();
            let m = n1 + n2;
            if m.norm() > 1e-12 {
                m / m.norm()
            } else {
                normal
            }
        } else {
            normal
        };
        return MemberSdf {
            value: sign * d,
            gradient: g,
            hessian: Matrix2::zeros(),
        };
    }
    let c = a + best_t * ab;
    let u = (q - c) / d;
    MemberSdf {
        value: sign * d,
        gradient: sign * u,
        hessian: sign * (Matrix2::identity() - u * u.transpose()) / d,
    }
}

/// Whether `polygon` (counter-clockwise) is convex: no edge turns clockwise from the one
/// before it.
pub(crate) fn is_convex(polygon: &Polygon) -> bool {
    let v = polygon.vertices();
    let n = v.len();
    (0..n).all(|e| {
        let a = v[(e + 1) % n] - v[e];
        let b = v[(e + 2) % n] - v[(e + 1) % n];
        a.x * b.y - a.y * b.x >= 0.0
    })
}

/// The largest signed distance to the edge lines of a convex `polygon`,
/// `max_e n_e . (q - a_e)` (`n_e` the outward unit normal of edge `e`, `a_e` its start).
///
/// It has the zero set and the sign of the exact signed distance (a point is inside a convex
/// polygon exactly when it is inside every edge's half-plane), equals it inside and in the
/// edge regions, and is below it in the vertex regions. It is piecewise affine: its gradient
/// is the normal of the maximizing edge and its Hessian is zero, so it has none of the vertex
/// regions' curvature `(I - n n^T) / d`, which grows without bound at the boundary.
pub(crate) fn member_edge_lines(polygon: &Polygon, q: &Point2<f64>) -> MemberSdf {
    let v = polygon.vertices();
    let n = v.len();
    let mut best = f64::NEG_INFINITY;
    let mut gradient = Vector2::zeros();
    for e in 0..n {
        let a = v[e];
        let ab = v[(e + 1) % n] - a;
        let normal = Vector2::new(ab.y, -ab.x) / ab.norm();
        let d = normal.dot(&(q - a));
        if d > best {
            best = d;
            gradient = normal;
        }
    }
    MemberSdf {
        value: best,
        gradient,
        hessian: Matrix2::zeros(),
    }
}

/// The centre and radius of a circle enclosing `polygon` (centre of its bounding box).
pub(crate) fn bounding_circle(polygon: &Polygon) -> (Point2<f64>, f64) {
    let (lo, hi) = polygon.bounds();
    let c = Point2::from((lo.coords + hi.coords) * 0.5);
    let r = polygon
        .vertices()
        .iter()
        .map(|v| (v - c).norm())
        .fold(0.0, f64::max);
    (c, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The square `[-1, 1]^2`.
    fn square() -> Polygon {
        Polygon::new(vec![
            Point2::new(-1.0, -1.0),
            Point2::new(1.0, -1.0),
            Point2::new(1.0, 1.0),
            Point2::new(-1.0, 1.0),
        ])
        .unwrap()
    }

    fn l_shape() -> Polygon {
        Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
            Point2::new(1.0, 1.0),
            Point2::new(1.0, 2.0),
            Point2::new(0.0, 2.0),
        ])
        .unwrap()
    }

    #[test]
    fn values_on_a_square() {
        let sq = square();
        let s = member_sdf(&sq, &Point2::new(3.0, 0.0));
        assert!((s.value - 2.0).abs() < 1e-15);
        assert!((s.gradient - Vector2::new(1.0, 0.0)).norm() < 1e-15);
        let s = member_sdf(&sq, &Point2::new(0.5, 0.0));
        assert!((s.value + 0.5).abs() < 1e-15);
        let s = member_sdf(&sq, &Point2::new(4.0, 5.0));
        assert!((s.value - 5.0).abs() < 1e-14);
        // On a vertex: zero, the bisector as gradient.
        let s = member_sdf(&sq, &Point2::new(1.0, 1.0));
        assert_eq!(s.value, 0.0);
        assert!((s.gradient - Vector2::new(1.0, 1.0) / 2f64.sqrt()).norm() < 1e-15);
    }

    #[test]
    fn edge_lines_on_a_square() {
        let sq = square();
        assert!(is_convex(&sq));
        assert!(!is_convex(&l_shape()));
        // Vertex region: the larger edge-line distance (1), below the exact distance (sqrt 2).
        let s = member_edge_lines(&sq, &Point2::new(2.0, 2.0));
        assert!((s.value - 1.0).abs() < 1e-15);
        assert!(s.value < member_sdf(&sq, &Point2::new(2.0, 2.0)).value);
        // Edge region and inside: the exact value.
        for q in [
            Point2::new(3.0, 0.5),
            Point2::new(0.5, 0.0),
            Point2::new(0.0, -1.0),
        ] {
            let (e, x) = (member_edge_lines(&sq, &q), member_sdf(&sq, &q));
            assert!((e.value - x.value).abs() < 1e-15, "{q}");
        }
        assert_eq!(member_edge_lines(&sq, &Point2::new(1.0, 1.0)).value, 0.0);
    }

    proptest! {
        /// The sign never accepts an inside point, and the value matches a brute-force
        /// distance to the boundary.
        #[test]
        fn sign_and_value_match_brute_force(x in -1.0f64..3.0, y in -1.0f64..3.0) {
            let p = l_shape();
            let q = Point2::new(x, y);
            let s = member_sdf(&p, &q);
            let d = crate::geometry::polygon::boundary_distance(p.vertices(), &q);
            prop_assert!((s.value.abs() - d).abs() < 1e-12);
            let inside = (0.0..2.0).contains(&x) && (0.0..2.0).contains(&y)
                && !(x > 1.0 && y > 1.0);
            if inside && d > 1e-9 {
                prop_assert!(s.value < 0.0);
            }
            if !inside && d > 1e-9 {
                prop_assert!(s.value > 0.0);
            }
        }

        /// Gradient and Hessian against central differences away from ridges.
        #[test]
        fn derivatives_match_differences(x in -1.0f64..3.0, y in -1.0f64..3.0) {
            let p = l_shape();
            let q = Point2::new(x, y);
            let s = member_sdf(&p, &q);
            prop_assume!(s.value.abs() > 1e-3);
            let h = 1e-6;
            for c in 0..2 {
                let mut dq = Vector2::zeros();
                dq[c] = h;
                let (sp, sm) = (member_sdf(&p, &(q + dq)), member_sdf(&p, &(q - dq)));
                // Skip points whose nearest feature changes within the stencil (a ridge).
                prop_assume!(((sp.gradient - sm.gradient).norm()) < 1e-3);
                prop_assert!(((sp.value - sm.value) / (2.0 * h) - s.gradient[c]).abs() < 1e-6);
                let hg = (sp.gradient - sm.gradient) / (2.0 * h);
                for r in 0..2 {
                    prop_assert!((hg[r] - s.hessian[(r, c)]).abs() < 1e-4);
                }
            }
        }
    }
}
