//! The `polygon` fuzz check of the geometry kernel, shared by `fuzz/fuzz_targets/polygon.rs`
//! and `tests/fuzz_regressions.rs` (both include this file with `#[path]`).
//!
//! Input layout (a byte cursor; missing bytes read as zero, so every input is usable):
//! - byte 0: vertex count `3 + b % 30`, the rest decoded as coordinates, each a tag byte and
//!   then either a raw little-endian `f64` (tag % 8 == 0: any bit pattern, NaN, huge, tiny) or an
//!   `i16 / 256` grid value (otherwise: makes coincident vertices, collinear and touching edges
//!   likely);
//! - then 1 to 3 member poses (grid translations, `i16 / 4096` rad), 0 to 8 query points
//!   (grid), a sweep direction and distance.
//!
//! Invariants, each against an independent computation written here (crossing-number inside
//! test, brute-force point-segment distances, monotone-chain hull):
//! - `Polygon::new` never panics; an accepted polygon has >= 3 finite, distinct vertices, stored
//!   counter-clockwise, a finite positive area and a finite centroid;
//! - for accepted polygons with coordinates within `WORKING_RANGE`: the composite signed
//!   distance is finite (unless every member is excluded), its sign agrees with the independent
//!   inside test away from the boundary, outside it equals the brute-force edge distance,
//!   inside it is at least that distance and is attained at a point on the union's boundary;
//!   gradients are finite and unit; the union's area lies between the largest member's and the
//!   sum, and its membership agrees with the inside test; a sweep succeeds and its area lies
//!   between `max(area, d w)` and `hull area + d w` (`w` the width across the sweep).

use effopt::geometry::boolean::{regions_contain, total_area, union_posed};
use effopt::geometry::composite::{Composite, Feature, Member};
use effopt::geometry::sweep::{sweep, SweepError};
use effopt::geometry::{Polygon, Pose};
use nalgebra::{Point2, Vector2};
use std::sync::Arc;

/// Coordinates beyond this magnitude only get the `Polygon::new` checks: products of
/// coordinates stay far from overflow, and relative tolerances stay meaningful.
const WORKING_RANGE: f64 = 1e6;

struct Cursor<'a> {
    data: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }
    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        for b in &mut out {
            *b = self.byte();
        }
        out
    }
    fn grid(&mut self) -> f64 {
        f64::from(i16::from_le_bytes(self.bytes())) / 256.0
    }
    fn coord(&mut self) -> f64 {
        if self.byte().is_multiple_of(8) {
            f64::from_le_bytes(self.bytes())
        } else {
            self.grid()
        }
    }
}

/// Runs the check on one input; panics when an invariant fails.
pub fn run(data: &[u8]) {
    run_with(data);
}

/// [`run`]; kept for the regression tests. Every known finding of this target is fixed
/// (docs/fuzzing.md), so nothing is tolerated any more and both are the same check.
#[allow(dead_code)] // used by tests/fuzz_regressions.rs, not by the fuzz target
pub fn run_strict(data: &[u8]) {
    run_with(data);
}

/// Relative size of the smallest feature `i_overlay`'s integer grid keeps apart (it snaps to
/// about 1e-12 of the bounding size; a margin of 1000 on top).
const RESOLUTION: f64 = 1e-9;

/// True when every edge is at least `RESOLUTION` times the polygon's size long and every
/// vertex that far from every edge not incident to it: features the boolean engine's grid
/// keeps apart and whose normals are well defined in `f64`.
fn resolvable(poly: &Polygon) -> bool {
    let (lo, hi) = poly.bounds();
    smallest_feature(poly) >= RESOLUTION * (hi - lo).norm()
}

/// The least edge length and distance of a vertex to an edge not incident to it.
fn smallest_feature(poly: &Polygon) -> f64 {
    let v = poly.vertices();
    let n = v.len();
    (0..n)
        .flat_map(|i| {
            std::iter::once((v[(i + 1) % n] - v[i]).norm()).chain(
                (0..n)
                    .filter(move |&e| e != i && (e + 1) % n != i)
                    .map(move |e| segment_distance(&v[i], &v[e], &v[(e + 1) % n])),
            )
        })
        .fold(f64::INFINITY, f64::min)
}

fn run_with(data: &[u8]) {
    let mut cur = Cursor { data, at: 0 };
    let n = 3 + usize::from(cur.byte() % 30);
    let verts: Vec<Point2<f64>> = (0..n)
        .map(|_| Point2::new(cur.coord(), cur.coord()))
        .collect();
    let Ok(poly) = Polygon::new(verts.clone()) else {
        return;
    };
    let in_range = verts
        .iter()
        .all(|v| v.x.abs() <= WORKING_RANGE && v.y.abs() <= WORKING_RANGE);
    check_polygon(&poly, &verts);
    if !in_range {
        return;
    }
    let poly = Arc::new(poly);
    let k = 1 + usize::from(cur.byte() % 3);
    let members: Vec<Member> = (0..k)
        .map(|owner| Member {
            polygon: poly.clone(),
            pose: Pose::new(
                cur.grid(),
                cur.grid(),
                f64::from(i16::from_le_bytes(cur.bytes())) / 4096.0,
            ),
            owner,
        })
        .collect();
    let m = usize::from(cur.byte() % 9);
    let mut points: Vec<Point2<f64>> = (0..m)
        .map(|_| Point2::new(cur.grid(), cur.grid()))
        .collect();
    // Always probe the first member's centroid and a vertex: inside and on-boundary cases.
    points.push(members[0].pose.transform_point(&poly.centroid()));
    points.push(members[0].pose.transform_point(&poly.vertices()[0]));
    let composite = Composite::new(members.clone());
    let scale = scale_of(&members, &points);
    let dir = Vector2::new(cur.grid(), cur.grid());
    let dist = cur.grid().abs();
    // Finding 1 (docs/fuzzing.md, fixed): `Polygon::new` refuses features below the
    // resolution, so every accepted polygon is resolvable.
    assert!(
        resolvable(&poly),
        "accepted a polygon with features below the resolution: {:?}",
        poly.vertices()
    );
    for p in &points {
        for exclude in std::iter::once(None).chain((0..k).map(Some)) {
            check_query(&composite, &members, p, exclude, scale);
        }
    }
    check_union(&members, &points, scale);
    check_sweep(&poly, &dir, dist);
}

fn check_polygon(poly: &Polygon, input: &[Point2<f64>]) {
    let v = poly.vertices();
    assert_eq!(v.len(), input.len());
    assert!(v.len() >= 3);
    assert!(v.iter().all(|p| p.x.is_finite() && p.y.is_finite()));
    let mut expect = input.to_vec();
    if poly.was_reversed() {
        expect.reverse();
    }
    assert_eq!(
        v,
        &expect[..],
        "stored vertices are not the input (or its reverse)"
    );
    for i in 0..v.len() {
        for j in i + 1..v.len() {
            assert_ne!(v[i], v[j], "accepted with vertices {i} and {j} coinciding");
        }
    }
    // Finding 3 (docs/fuzzing.md, fixed): coordinates beyond 1e100 are refused, so area and
    // centroid are finite for every accepted polygon.
    let a = poly.area();
    assert!(
        a.is_finite() && a > 0.0,
        "accepted polygon with area {a}: {v:?}"
    );
    let c = poly.centroid();
    assert!(
        c.x.is_finite() && c.y.is_finite(),
        "centroid {c:?} of {v:?}"
    );
}

fn scale_of(members: &[Member], points: &[Point2<f64>]) -> f64 {
    let mut s: f64 = 1.0;
    for m in members {
        for v in m.polygon.vertices() {
            let w = m.pose.transform_point(v);
            s = s.max(w.x.abs()).max(w.y.abs());
        }
    }
    for p in points {
        s = s.max(p.x.abs()).max(p.y.abs());
    }
    s
}

/// `p` in member `m`'s own frame, computed here from the pose convention
/// `w = R(theta) l + t` (not through `Pose`).
fn to_local(m: &Member, p: &Point2<f64>) -> Point2<f64> {
    let (s, c) = m.pose.theta.sin_cos();
    let (dx, dy) = (p.x - m.pose.x, p.y - m.pose.y);
    Point2::new(c * dx + s * dy, -s * dx + c * dy)
}

/// Crossing-number inside test (boundary points: either answer).
fn inside_polygon(v: &[Point2<f64>], p: &Point2<f64>) -> bool {
    let mut inside = false;
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

fn segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

fn boundary_distance(v: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| segment_distance(p, &v[i], &v[(i + 1) % n]))
        .fold(f64::INFINITY, f64::min)
}

fn check_query(
    composite: &Composite,
    members: &[Member],
    p: &Point2<f64>,
    exclude: Option<usize>,
    scale: f64,
) {
    let tol = 1e-9 * scale;
    let active: Vec<&Member> = members
        .iter()
        .filter(|m| Some(m.owner) != exclude)
        .collect();
    let q = composite.signed_distance(p, exclude);
    if active.is_empty() {
        assert_eq!(q.distance, f64::INFINITY, "every member excluded");
        return;
    }
    let ctx = || format!("p = {p:?}, exclude = {exclude:?}, members = {members:?}, q = {q:?}");
    assert!(q.distance.is_finite(), "non-finite distance: {}", ctx());
    let local = |m: &Member, x: &Point2<f64>| to_local(m, x);
    let inside = active
        .iter()
        .any(|m| inside_polygon(m.polygon.vertices(), &local(m, p)));
    let brute = active
        .iter()
        .map(|m| boundary_distance(m.polygon.vertices(), &local(m, p)))
        .fold(f64::INFINITY, f64::min);
    if brute > tol {
        assert_eq!(
            q.distance < 0.0,
            inside,
            "sign disagrees with the inside test: {}",
            ctx()
        );
        if !inside {
            assert!(
                (q.distance - brute).abs() <= tol,
                "outside distance {} != brute {brute}: {}",
                q.distance,
                ctx()
            );
        }
    }
    // Near a member's edge nothing more is asserted: such a point may be deep inside another
    // member, so neither the sign nor the size of the distance follows from `brute` alone.
    assert!(
        q.distance.abs() >= brute - tol,
        "|distance| below the nearest edge {brute}: {}",
        ctx()
    );
    // The reported closest point: at |distance| from p, on an active member's edge, and inside
    // no active member by more than the tolerance (so on the union's boundary).
    assert!(
        ((p - q.closest).norm() - q.distance.abs()).abs() <= tol,
        "closest point not at |distance|: {}",
        ctx()
    );
    assert!(q.member < members.len(), "{}", ctx());
    let owner_m = &members[q.member];
    assert_eq!(q.owner, owner_m.owner, "{}", ctx());
    assert_ne!(
        Some(q.owner),
        exclude,
        "closest feature on an excluded member: {}",
        ctx()
    );
    let on_member = boundary_distance(owner_m.polygon.vertices(), &local(owner_m, &q.closest));
    assert!(
        on_member <= tol,
        "closest point {on_member} off its member's boundary: {}",
        ctx()
    );
    for m in &active {
        let l = local(m, &q.closest);
        if inside_polygon(m.polygon.vertices(), &l) {
            let depth = boundary_distance(m.polygon.vertices(), &l);
            assert!(
                depth <= tol,
                "closest point {depth} deep inside a member: {}",
                ctx()
            );
        }
    }
    let nv = owner_m.polygon.len();
    match q.feature {
        Feature::Edge(e) | Feature::Vertex(e) => assert!(e < nv, "{}", ctx()),
    }
    let g = q.gradient_point();
    assert!(g.x.is_finite() && g.y.is_finite(), "{}", ctx());
    // Finding 2 (docs/fuzzing.md, fixed): unit also within rounding of the boundary.
    assert!(
        (g.norm() - 1.0).abs() <= 1e-6,
        "gradient not unit: {}",
        ctx()
    );
    for (i, pg) in q.pose_gradients(composite).into_iter().flatten() {
        assert!(i < members.len());
        // Finding 6 (docs/fuzzing.md, fixed): finite also at crossings of nearly parallel
        // edges.
        assert!(
            pg.iter().all(|x| x.is_finite()),
            "pose gradient {pg:?}: {}",
            ctx()
        );
    }
}

fn check_union(members: &[Member], points: &[Point2<f64>], scale: f64) {
    let regions = union_posed(members.iter().map(|m| (&*m.polygon, m.pose)));
    let area = total_area(&regions);
    let one = members[0].polygon.area();
    let tol_area = 1e-9 * scale * scale;
    assert!(area.is_finite(), "union area {area}");
    assert!(
        area >= one - tol_area,
        "union area {area} below a member's {one}"
    );
    assert!(
        area <= one * members.len() as f64 + tol_area,
        "union area {area} above the sum"
    );
    let tol = 1e-9 * scale;
    for p in points {
        let brute = members
            .iter()
            .map(|m| boundary_distance(m.polygon.vertices(), &to_local(m, p)))
            .fold(f64::INFINITY, f64::min);
        if brute > tol {
            let inside = members
                .iter()
                .any(|m| inside_polygon(m.polygon.vertices(), &to_local(m, p)));
            assert_eq!(
                regions_contain(&regions, p),
                inside,
                "union membership of {p:?}"
            );
        }
    }
}

fn hull_area(v: &[Point2<f64>]) -> f64 {
    let mut pts: Vec<Point2<f64>> = v.to_vec();
    pts.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    let cross = |o: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>| {
        (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x)
    };
    let mut hull: Vec<Point2<f64>> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &Point2<f64>>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= start + 2
                && cross(&hull[hull.len() - 2], &hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    let n = hull.len();
    0.5 * (0..n)
        .map(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
}

fn check_sweep(poly: &Polygon, dir: &Vector2<f64>, dist: f64) {
    if dir.norm() == 0.0 {
        return;
    }
    let (blo, bhi) = poly.bounds();
    let size = (bhi - blo).norm();
    // Finding 1 (docs/fuzzing.md, fixed): a polygon with features below the grid resolution of
    // its own sweep is refused with a typed error, and only then.
    let resolution = RESOLUTION * (size + dist);
    let below = smallest_feature(poly) < resolution;
    let swept = match sweep(poly, dir, dist) {
        Err(SweepError::BelowResolution { .. }) if below => return,
        Ok(_) if below => panic!(
            "sweep accepted features below {resolution:e}: polygon {:?}, dir {dir:?}, dist {dist}",
            poly.vertices()
        ),
        Ok(s) => s,
        // Finding 4 (docs/fuzzing.md, fixed): the outline is cleaned into a simple polygon.
        Err(e) => panic!(
            "sweep of a valid polygon failed: {e}; polygon {:?}, dir {dir:?}, dist {dist}",
            poly.vertices()
        ),
    };
    let u = dir.normalize();
    let across = Vector2::new(-u.y, u.x);
    let (lo, hi) = poly
        .vertices()
        .iter()
        .map(|v| v.coords.dot(&across))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let width = hi - lo;
    let s = size.max(1.0) + dist;
    let tol = 1e-9 * s * s;
    let area = swept.area();
    let lower = poly.area().max(dist * width);
    let upper = hull_area(poly.vertices()) + dist * width;
    assert!(
        area >= lower - tol && area <= upper + tol,
        "swept area {area} outside [{lower}, {upper}]: polygon {:?}, dir {dir:?}, dist {dist}",
        poly.vertices()
    );
}
