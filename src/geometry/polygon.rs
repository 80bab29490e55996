//! Simple polygons: validated on construction, stored counter-clockwise.

use nalgebra::{Point2, Vector2};
use thiserror::Error;

/// Why a vertex list is not a simple polygon.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PolygonError {
    /// Fewer than three vertices.
    #[error("a polygon needs at least 3 vertices, got {0}")]
    TooFewVertices(usize),
    /// A coordinate is NaN, infinite, or beyond [`MAX_COORDINATE`] in magnitude (where the
    /// products in the area and centroid would overflow).
    #[error("vertex {0} has a non-finite coordinate or one beyond 1e100 in magnitude")]
    NonFinite(usize),
    /// Two vertices coincide, exactly or within the numerical resolution
    /// ([`RESOLUTION`] times the bounding box diagonal); includes the first vertex repeated at
    /// the end.
    #[error("vertices {0} and {1} coincide (within 1e-9 of the polygon's size)")]
    RepeatedVertex(usize, usize),
    /// The enclosed area is zero (all vertices on a line, or a degenerate loop), or the
    /// polygon is smaller than [`MIN_SIZE`] across.
    #[error("the polygon has zero area")]
    ZeroArea,
    /// Two non-adjacent edges cross or touch, or a vertex lies within the numerical resolution
    /// ([`RESOLUTION`] times the bounding box diagonal) of an edge not incident to it (then the
    /// indices are that edge and an edge incident to the vertex), or two adjacent edges fold
    /// back into a spike narrower than [`SPIKE_RESOLUTION`] (then the indices are those edges).
    #[error("edges {0} and {1} intersect: the polygon is not simple")]
    SelfIntersecting(usize, usize),
}

/// The largest coordinate magnitude [`Polygon::new`] accepts: every product in the area,
/// centroid and edge-normal computations stays finite.
pub const MAX_COORDINATE: f64 = 1e100;

/// The smallest bounding box diagonal [`Polygon::new`] accepts: squared feature lengths stay
/// far from `f64` underflow.
pub const MIN_SIZE: f64 = 1e-100;

/// The relative numerical resolution of a polygon: vertices closer than `RESOLUTION` times the
/// bounding box diagonal to each other or to a non-incident edge are refused. `i_overlay`
/// snaps to about 1e-12 of the bounds; the margin of 1000 keeps accepted features apart
/// through Boolean operations, and edge normals well defined.
pub const RESOLUTION: f64 = 1e-9;

/// The narrowest spike [`Polygon::new`] accepts, relative to the bounding box diagonal: the
/// height of a vertex whose adjacent edges fold back (interior angle under 90 degrees) over the
/// longest side of its triangle with its neighbours. Four times [`RESOLUTION`], the flatness
/// below which the Boolean and sweep outputs' cleaning removes a vertex.
pub const SPIKE_RESOLUTION: f64 = 4.0 * RESOLUTION;

/// A simple polygon (no self-intersections, non-zero area), its vertices stored
/// counter-clockwise whatever the input orientation.
///
/// Edge `e` runs from vertex `e` to vertex `(e + 1) % n` *in the stored order*; when the input
/// was clockwise the stored order is the reverse of the input, and [`Polygon::was_reversed`]
/// says so (callers that index edges as written in a file need it).
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    vertices: Vec<Point2<f64>>,
    reversed: bool,
}

impl Polygon {
    /// Validates `vertices` as a simple polygon and stores it counter-clockwise.
    ///
    /// # Errors
    /// [`PolygonError`] when there are fewer than 3 vertices, a coordinate is not finite or
    /// beyond [`MAX_COORDINATE`], two vertices coincide, the area is zero (or the polygon is
    /// smaller than [`MIN_SIZE`]), two non-adjacent edges intersect, or a feature is below the
    /// numerical resolution ([`RESOLUTION`] times the bounding box diagonal: two vertices that
    /// close, or a vertex that close to an edge not incident to it).
    ///
    /// ```
    /// use effopt::geometry::Polygon;
    /// use nalgebra::Point2;
    /// let cw = vec![Point2::new(0.0, 0.0), Point2::new(0.0, 1.0), Point2::new(1.0, 0.0)];
    /// let p = Polygon::new(cw).unwrap();
    /// assert!(p.was_reversed());
    /// assert!((p.area() - 0.5).abs() < 1e-12);
    /// ```
    pub fn new(vertices: Vec<Point2<f64>>) -> Result<Self, PolygonError> {
        let n = vertices.len();
        if n < 3 {
            return Err(PolygonError::TooFewVertices(n));
        }
        if let Some(i) = vertices
            .iter()
            .position(|v| !(v.x.abs() <= MAX_COORDINATE && v.y.abs() <= MAX_COORDINATE))
        {
            return Err(PolygonError::NonFinite(i));
        }
        for i in 0..n {
            for j in i + 1..n {
                if vertices[i] == vertices[j] {
                    return Err(PolygonError::RepeatedVertex(i, j));
                }
            }
        }
        // Crossing edges before the area: a bow-tie has zero signed area but is reported as
        // self-intersecting.
        for i in 0..n {
            for j in i + 1..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if adjacent {
                    continue;
                }
                let (a, b) = (vertices[i], vertices[(i + 1) % n]);
                let (c, d) = (vertices[j], vertices[(j + 1) % n]);
                if segments_intersect(&a, &b, &c, &d) {
                    return Err(PolygonError::SelfIntersecting(i, j));
                }
            }
        }
        let area2 = signed_area2(&vertices);
        let scale = bounding_scale(&vertices);
        // A NaN area (overflow) is refused too.
        if area2.is_nan() || area2.abs() <= 1e-14 * scale * scale || scale < MIN_SIZE {
            return Err(PolygonError::ZeroArea);
        }
        // Adjacent edges that fold back onto each other also break simplicity (reported
        // first), and so does a spike (adjacent edges folding back, interior angle under 90
        // degrees) thinner than `SPIKE_RESOLUTION` of the size: the Boolean outputs' cleaning
        // (`boolean`, `sweep`) takes such tips for zero-width by-products, so they would not
        // survive a union or a sweep (fuzz findings 8 and 9: slivers 1e-9 of their length
        // wide).
        let (mut fold, mut spike) = (None, None);
        for i in 0..n {
            let a = vertices[(i + n - 1) % n];
            let b = vertices[i];
            let c = vertices[(i + 1) % n];
            let (u, v) = (b - a, c - b);
            if u.dot(&v) >= 0.0 {
                continue;
            }
            if fold.is_none() && cross(&u, &v).abs() <= 1e-14 * u.norm() * v.norm() {
                fold = Some(i);
            }
            let longest = u.norm().max(v.norm()).max((c - a).norm());
            if spike.is_none() && cross(&u, &(c - a)).abs() < SPIKE_RESOLUTION * scale * longest {
                spike = Some(i);
            }
        }
        if let Some(i) = fold.or(spike) {
            return Err(PolygonError::SelfIntersecting((i + n - 1) % n, i));
        }
        // Features below the resolution: measured exactly as the checks in fuzz/checks do.
        let tol = RESOLUTION * scale;
        for i in 0..n {
            for j in i + 1..n {
                if (vertices[i] - vertices[j]).norm() < tol {
                    return Err(PolygonError::RepeatedVertex(i, j));
                }
            }
        }
        for i in 0..n {
            for e in 0..n {
                if e == i || (e + 1) % n == i {
                    continue;
                }
                if segment_distance(&vertices[i], &vertices[e], &vertices[(e + 1) % n]) < tol {
                    return Err(PolygonError::SelfIntersecting(e, i));
                }
            }
        }
        let mut vertices = vertices;
        let reversed = area2 < 0.0;
        if reversed {
            vertices.reverse();
        }
        Ok(Self { vertices, reversed })
    }

    /// Whether `p` is inside the polygon ([`winds_around`]; a point on the boundary may land
    /// on either side).
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        winds_around(&self.vertices, p)
    }

    /// The vertices, counter-clockwise.
    pub fn vertices(&self) -> &[Point2<f64>] {
        &self.vertices
    }

    /// The number of vertices (and of edges).
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// Always false: a valid polygon has at least 3 vertices.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// True when the input was clockwise, so that the stored order is the input's reversed.
    pub fn was_reversed(&self) -> bool {
        self.reversed
    }

    /// The edge `e` as `(start, end)`, counter-clockwise order.
    pub fn edge(&self, e: usize) -> (Point2<f64>, Point2<f64>) {
        let n = self.vertices.len();
        (self.vertices[e % n], self.vertices[(e + 1) % n])
    }

    /// The enclosed area (positive).
    pub fn area(&self) -> f64 {
        0.5 * signed_area2(&self.vertices)
    }

    /// The vertex centroid's complement: the area centroid of the enclosed region.
    pub fn centroid(&self) -> Point2<f64> {
        let n = self.vertices.len();
        let (mut cx, mut cy, mut a2) = (0.0, 0.0, 0.0);
        for i in 0..n {
            let (p, q) = (self.vertices[i], self.vertices[(i + 1) % n]);
            let c = p.x * q.y - q.x * p.y;
            a2 += c;
            cx += (p.x + q.x) * c;
            cy += (p.y + q.y) * c;
        }
        Point2::new(cx / (3.0 * a2), cy / (3.0 * a2))
    }

    /// The smallest feature: the least distance between two vertices or from a vertex to an
    /// edge not incident to it (at least [`RESOLUTION`] times the bounding box diagonal for
    /// every polygon [`Polygon::new`] accepts). `O(n^2)`.
    pub(crate) fn feature_size(&self) -> f64 {
        let v = &self.vertices;
        let n = v.len();
        let mut least = f64::INFINITY;
        for i in 0..n {
            least = least.min((v[(i + 1) % n] - v[i]).norm());
            for e in 0..n {
                if e != i && (e + 1) % n != i {
                    least = least.min(segment_distance(&v[i], &v[e], &v[(e + 1) % n]));
                }
            }
        }
        least
    }

    /// Axis-aligned bounds `(min, max)`.
    pub fn bounds(&self) -> (Point2<f64>, Point2<f64>) {
        let mut lo = self.vertices[0];
        let mut hi = self.vertices[0];
        for v in &self.vertices {
            lo = Point2::new(lo.x.min(v.x), lo.y.min(v.y));
            hi = Point2::new(hi.x.max(v.x), hi.y.max(v.y));
        }
        (lo, hi)
    }
}

/// Twice the signed area (positive for counter-clockwise vertex order).
pub fn signed_area2(vertices: &[Point2<f64>]) -> f64 {
    let n = vertices.len();
    (0..n)
        .map(|i| {
            let (p, q) = (vertices[i], vertices[(i + 1) % n]);
            p.x * q.y - q.x * p.y
        })
        .sum()
}

fn bounding_scale(vertices: &[Point2<f64>]) -> f64 {
    let mut lo = vertices[0];
    let mut hi = vertices[0];
    for v in vertices {
        lo = Point2::new(lo.x.min(v.x), lo.y.min(v.y));
        hi = Point2::new(hi.x.max(v.x), hi.y.max(v.y));
    }
    (hi - lo).norm().max(f64::MIN_POSITIVE)
}

/// The distance from `p` to the closed segment `ab` (the distance to `a` when `a == b`).
pub fn segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let l2 = ab.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

/// The distance from `p` to the boundary of the closed loop `l` (its last vertex joined to its
/// first).
pub fn boundary_distance(l: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let n = l.len();
    (0..n)
        .map(|i| segment_distance(p, &l[i], &l[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

/// The signed distance from `p` to the simple loop `l`: negative inside, positive outside.
pub fn signed_distance(l: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let d = boundary_distance(l, p);
    if winds_around(l, p) {
        -d
    } else {
        d
    }
}

/// Whether the closed loop `l` (either orientation, its last vertex joined to its first) winds
/// around `p` an odd number of times: the crossing-number test, the one point-in-polygon test
/// of the crate. Points exactly on the boundary may land on either side (a measure-zero set).
#[inline]
pub fn winds_around(l: &[Point2<f64>], p: &Point2<f64>) -> bool {
    let n = l.len();
    let mut inside = false;
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (l[j], l[i]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// The 2D cross product `u_x v_y - u_y v_x`.
pub fn cross(u: &Vector2<f64>, v: &Vector2<f64>) -> f64 {
    u.x * v.y - u.y * v.x
}

/// True when the closed segments `ab` and `cd` share a point.
///
/// An orientation within the rounding error of its cross product (a few ulps of
/// `|u| |v|`) counts as collinear: two collinear, disjoint edges of a rotated polygon (the two
/// shoulders of a T) otherwise get orientations of random sign from rounding and can be taken
/// for a crossing.
pub fn segments_intersect(
    a: &Point2<f64>,
    b: &Point2<f64>,
    c: &Point2<f64>,
    d: &Point2<f64>,
) -> bool {
    let orient = |u: Vector2<f64>, v: Vector2<f64>| {
        let o = cross(&u, &v);
        if o.abs() <= 16.0 * f64::EPSILON * u.norm() * v.norm() {
            0.0
        } else {
            o
        }
    };
    let d1 = orient(b - a, c - a);
    let d2 = orient(b - a, d - a);
    let d3 = orient(d - c, a - c);
    let d4 = orient(d - c, b - c);
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    let on = |p: &Point2<f64>, q: &Point2<f64>, r: &Point2<f64>, o: f64| {
        o == 0.0
            && r.x >= p.x.min(q.x)
            && r.x <= p.x.max(q.x)
            && r.y >= p.y.min(q.y)
            && r.y <= p.y.max(q.y)
    };
    on(a, b, c, d1) || on(a, b, d, d2) || on(c, d, a, d3) || on(c, d, b, d4)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A T's two shoulders lie on one line; rotated, translated and scaled, rounding used to
    /// give their orientations random signs and make them cross.
    #[test]
    fn a_rotated_t_is_simple_at_every_angle() {
        let (w, h, s, t) = (1.3, 1.1, 0.3, 0.25);
        let raw = [
            [-s / 2.0, 0.0],
            [s / 2.0, 0.0],
            [s / 2.0, h - t],
            [w / 2.0, h - t],
            [w / 2.0, h],
            [-w / 2.0, h],
            [-w / 2.0, h - t],
            [-s / 2.0, h - t],
        ];
        for k in 0..20_000 {
            let a = k as f64 * 0.0031 - 3.1;
            let (scale, dx) = (1.0 + (k % 97) as f64, 0.01 * (k % 31) as f64 - 0.15);
            let (sn, cs) = a.sin_cos();
            let v: Vec<Point2<f64>> = raw
                .iter()
                .map(|p| {
                    let (x, y) = (cs * p[0] - sn * p[1] + dx, sn * p[0] + cs * p[1] - dx);
                    Point2::new(scale * x, scale * y)
                })
                .collect();
            assert!(Polygon::new(v).is_ok(), "angle {a}, scale {scale}");
        }
    }

    fn pts(v: &[[f64; 2]]) -> Vec<Point2<f64>> {
        v.iter().map(|p| Point2::new(p[0], p[1])).collect()
    }

    #[test]
    fn rejects_invalid_input() {
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [1., 0.]])),
            Err(PolygonError::TooFewVertices(2))
        );
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [1., f64::NAN], [0., 1.]])),
            Err(PolygonError::NonFinite(1))
        );
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [1., 0.], [0., 1.], [0., 0.]])),
            Err(PolygonError::RepeatedVertex(0, 3))
        );
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [1., 1.], [2., 2.]])),
            Err(PolygonError::ZeroArea)
        );
        assert!(matches!(
            Polygon::new(pts(&[[0., 0.], [3., 0.], [0., 2.], [2., 2.]])),
            Err(PolygonError::SelfIntersecting(_, _))
        ));
    }

    #[test]
    fn rejects_features_below_resolution_and_huge_coordinates() {
        // Two vertices 1e-12 apart in a polygon of size ~1.4.
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [1., 0.], [1., 1e-12], [0., 1.]])),
            Err(PolygonError::RepeatedVertex(1, 2))
        );
        // Vertex 3 within 1e-11 of edge 0 (not incident to it).
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [2., 0.], [2., 1.], [1., 1e-11], [0., 1.]])),
            Err(PolygonError::SelfIntersecting(0, 3))
        );
        // The same shapes at a resolvable size are fine.
        assert!(Polygon::new(pts(&[[0., 0.], [1., 0.], [1., 1e-6], [0., 1.]])).is_ok());
        assert!(Polygon::new(pts(&[[0., 0.], [2., 0.], [2., 1.], [1., 1e-6], [0., 1.]])).is_ok());
        // Beyond the coordinate range, and below the minimum size.
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [2e100, 0.], [0., 1.]])),
            Err(PolygonError::NonFinite(1))
        );
        assert_eq!(
            Polygon::new(pts(&[[0., 0.], [1e-101, 0.], [0., 1e-101]])),
            Err(PolygonError::ZeroArea)
        );
        let big = Polygon::new(pts(&[[0., 0.], [1e100, 0.], [0., 1e100]])).unwrap();
        assert!(big.area().is_finite() && big.centroid().x.is_finite());
    }

    #[test]
    fn stores_counter_clockwise() {
        let p = Polygon::new(pts(&[[0., 0.], [1., 0.], [1., 1.], [0., 1.]])).unwrap();
        assert!(!p.was_reversed());
        assert!((p.area() - 1.0).abs() < 1e-12);
        let c = p.centroid();
        assert!((c.x - 0.5).abs() < 1e-12 && (c.y - 0.5).abs() < 1e-12);
    }
}
