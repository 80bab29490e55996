//! Closing one jaw on one object: the exact first touch of a translating polygon (the jaw
//! profile) against a fixed polygon (the object), and the contacts made there.
//!
//! Both polygons are given in the *closing frame* `(u, y)` of the jaw: `u = s_j x` of the jaw
//! frame `E_j`, so the jaw moves toward `+u` (thesis Sec. 3.1.1: jaw 0 closes along `+x`,
//! jaw 1 along `-x`). The jaw comes from far away (`u = -inf`), as in the sweep of Sec. 3.3.
//! On a horizontal line `y` met by both, the jaw first meets the object where its rightmost
//! point reaches the object's leftmost point, so the travel at first touch is
//!
//! ```text
//! tau* = min_y g(y),   g(y) = minO(y) - maxJ(y),
//! ```
//!
//! over the heights both polygons span. Between consecutive vertex heights of either polygon
//! the edges crossing a line and their order are fixed (the polygons are simple), so `minO`
//! and `maxJ` are linear there: each band's `g` is linear and its minimum is at a band end,
//! evaluated as the one-sided limit from inside the band (the closed polygons' slices at a
//! vertex height are the limits of the open bands' slices on either side). This is exact,
//! with no sampling in `y`.
//!
//! After the jaw has moved by `tau*`, the gap on line `y` is `g(y) - tau*`. The contacts made
//! are the connected parts of `{y : g(y) - tau* <= tolerance}` (the tolerance models the
//! compliance of the pads: a contact within it closes under the preload), each a [`Touch`].
//! Forces act where the features change: every band end in a touch is a [`Candidate`],
//! classified as a jaw vertex on an object edge, an object vertex on a jaw edge, or a vertex
//! on a vertex; a band within the tolerance at both ends is a [`Strip`], a line contact.

use nalgebra::{Point2, Vector2};

/// Which features meet at a contact point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feature {
    /// A jaw vertex, or a jaw edge within the tolerance, on the interior of object edge `edge`
    /// (index into the object's edge list): the contact normal is that edge's.
    ObjectEdge {
        /// The object edge.
        edge: usize,
    },
    /// An object vertex on the interior of a jaw edge: the contact normal is the jaw edge's,
    /// here in the closing frame pointing into the object (toward `+u`).
    JawEdge {
        /// The jaw edge's unit normal, closing frame, toward the object.
        normal: Vector2<f64>,
        /// The object vertex (index into the object's vertex list).
        vertex: usize,
    },
    /// An object vertex on a jaw vertex: the normal is anything in the vertices' cones.
    Vertices {
        /// The object vertex.
        vertex: usize,
    },
}

/// One connected contact region made at the first touch: `{y : gap(y) <= tolerance}`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    /// Lowest height of the region.
    pub y_lo: f64,
    /// Highest height of the region.
    pub y_hi: f64,
}

/// A point of a contact region where the features change (a vertex height of either
/// polygon) and the gap is within the tolerance: where contact forces can act.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The object's boundary point, closing frame.
    pub point: Point2<f64>,
    /// The gap there (>= 0 up to rounding).
    pub gap: f64,
    /// The features meeting there.
    pub feature: Feature,
    /// The region (index into [`Closing::touches`]).
    pub touch: usize,
}

/// A band where a jaw edge lies within the tolerance of object edge `edge` all along (a
/// line contact: forces can act anywhere along it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Lowest height.
    pub y_lo: f64,
    /// Highest height.
    pub y_hi: f64,
    /// The object edge.
    pub edge: usize,
    /// The region (index into [`Closing::touches`]).
    pub touch: usize,
}

/// The result of closing a jaw on an object.
#[derive(Debug, Clone, PartialEq)]
pub struct Closing {
    /// The jaw's travel `tau*` along `+u` from its planned place to the first touch.
    pub travel: f64,
    /// The first touching point (object boundary), closing frame.
    pub first_touch: Point2<f64>,
    /// The contact regions within the tolerance, in increasing `y`.
    pub touches: Vec<Touch>,
    /// Their feature points, in increasing `y`.
    pub candidates: Vec<Candidate>,
    /// Their parallel stretches.
    pub strips: Vec<Strip>,
}

/// A linear piece `u(y) = u0 + slope (y - y0)` of a polygon's left or right boundary.
#[derive(Debug, Clone, Copy)]
struct Piece {
    edge: usize,
    u0: f64,
    y0: f64,
    slope: f64,
}

impl Piece {
    fn at(&self, y: f64) -> f64 {
        self.u0 + self.slope * (y - self.y0)
    }
}

/// The leftmost (`sign = -1`) or rightmost (`sign = +1`) edge crossing height `y` strictly.
fn extreme_piece(poly: &[Point2<f64>], edges: &[usize], y: f64, sign: f64) -> Option<Piece> {
    let n = poly.len();
    let mut best: Option<(f64, Piece)> = None;
    for &e in edges {
        let a = poly[e];
        let b = poly[(e + 1) % n];
        if (a.y < y && y < b.y) || (b.y < y && y < a.y) {
            let slope = (b.x - a.x) / (b.y - a.y);
            let piece = Piece {
                edge: e,
                u0: a.x,
                y0: a.y,
                slope,
            };
            let u = piece.at(y);
            if best.as_ref().is_none_or(|(bu, _)| sign * u > sign * bu) {
                best = Some((u, piece));
            }
        }
    }
    best.map(|(_, p)| p)
}

/// A band between two consecutive breakpoints with the linear pieces of both boundaries.
#[derive(Debug, Clone, Copy)]
struct Band {
    lo: f64,
    hi: f64,
    object: Piece,
    jaw: Piece,
}

impl Band {
    fn g(&self, y: f64) -> f64 {
        self.object.at(y) - self.jaw.at(y)
    }
}

/// The y range of a polygon.
fn y_range(poly: &[Point2<f64>]) -> (f64, f64) {
    poly.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        })
}

/// Closes the jaw polygon `jaw` on the object polygon `object` (both closing frame, simple,
/// either orientation); `tolerance` is the contact gap that counts as touching, `eps` the
/// length below which two points are one (feature classification). `None` when the jaw does
/// not meet the object at all (their height ranges do not overlap).
pub fn close_jaw(
    object: &[Point2<f64>],
    jaw: &[Point2<f64>],
    tolerance: f64,
    eps: f64,
) -> Option<Closing> {
    let (olo, ohi) = y_range(object);
    let (jlo, jhi) = y_range(jaw);
    let lo = olo.max(jlo);
    let hi = ohi.min(jhi);
    if hi <= lo || hi.is_nan() || lo.is_nan() {
        return None;
    }
    let object_edges: Vec<usize> = (0..object.len()).collect();
    // Only jaw edges meeting the overlap band can matter.
    let nj = jaw.len();
    let jaw_edges: Vec<usize> = (0..nj)
        .filter(|&e| {
            let (a, b) = (jaw[e].y, jaw[(e + 1) % nj].y);
            a.max(b) >= lo && a.min(b) <= hi
        })
        .collect();
    let mut ys: Vec<f64> = object
        .iter()
        .map(|p| p.y)
        .chain(jaw_edges.iter().map(|&e| jaw[e].y))
        .filter(|&y| y > lo && y < hi)
        .collect();
    ys.push(lo);
    ys.push(hi);
    ys.sort_by(f64::total_cmp);
    ys.dedup();
    let mut bands = Vec::with_capacity(ys.len());
    for w in ys.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let mid = 0.5 * (a + b);
        if let (Some(o), Some(j)) = (
            extreme_piece(object, &object_edges, mid, -1.0),
            extreme_piece(jaw, &jaw_edges, mid, 1.0),
        ) {
            bands.push(Band {
                lo: a,
                hi: b,
                object: o,
                jaw: j,
            });
        }
    }
    // Eq. tau* = min_y g(y), at band ends.
    let (mut travel, mut y_first) = (f64::INFINITY, lo);
    for b in &bands {
        for y in [b.lo, b.hi] {
            let g = b.g(y);
            if g < travel {
                travel = g;
                y_first = y;
            }
        }
    }
    if !travel.is_finite() {
        return None;
    }
    let first_band = bands
        .iter()
        .find(|b| b.lo <= y_first && y_first <= b.hi)
        .copied()?;
    let first_touch = Point2::new(first_band.object.at(y_first), y_first);

    // The regions where g - tau* <= tolerance, band by band (g is linear in each band).
    let mut touches: Vec<Touch> = Vec::new();
    let mut candidates: Vec<Candidate> = Vec::new();
    let mut strips: Vec<Strip> = Vec::new();
    let mut open: Option<Touch> = None;
    for b in &bands {
        let (ga, gb) = (b.g(b.lo) - travel, b.g(b.hi) - travel);
        let inside = |g: f64| g <= tolerance;
        let part = match (inside(ga), inside(gb)) {
            (true, true) => Some((b.lo, b.hi)),
            (true, false) => Some((b.lo, b.lo + (tolerance - ga) / (gb - ga) * (b.hi - b.lo))),
            (false, true) => Some((b.lo + (tolerance - ga) / (gb - ga) * (b.hi - b.lo), b.hi)),
            (false, false) => None,
        };
        let Some((pa, pb)) = part else {
            touches.extend(open.take());
            continue;
        };
        match open.as_mut() {
            Some(t) if pa <= t.y_hi + eps => t.y_hi = pb,
            _ => {
                touches.extend(open.take());
                open = Some(Touch { y_lo: pa, y_hi: pb });
            }
        }
        let touch = touches.len();
        for (y, g) in [(b.lo, ga), (b.hi, gb)] {
            if !inside(g) {
                continue;
            }
            // A breakpoint shared with the previous band: keep the smaller gap's side.
            if let Some(last) = candidates.last_mut() {
                if (last.point.y - y).abs() <= eps {
                    if g < last.gap {
                        *last = classify(b, y, g, touch, object, jaw, eps);
                    }
                    continue;
                }
            }
            candidates.push(classify(b, y, g, touch, object, jaw, eps));
        }
        // Jaw and object edges within the tolerance along the whole band: a line contact.
        if inside(ga) && inside(gb) {
            strips.push(Strip {
                y_lo: b.lo,
                y_hi: b.hi,
                edge: b.object.edge,
                touch,
            });
        }
    }
    touches.extend(open.take());
    Some(Closing {
        travel,
        first_touch,
        touches,
        candidates,
        strips,
    })
}

/// Classifies the features meeting at height `y` of band `band` (module docs).
fn classify(
    band: &Band,
    y: f64,
    gap: f64,
    touch: usize,
    object: &[Point2<f64>],
    jaw: &[Point2<f64>],
    eps: f64,
) -> Candidate {
    let po = Point2::new(band.object.at(y), y);
    let pj = Point2::new(band.jaw.at(y), y);
    let object_vertex = object.iter().position(|v| (v - po).norm() <= eps);
    let jaw_vertex = jaw.iter().any(|v| (v - pj).norm() <= eps);
    let parallel = (band.object.slope - band.jaw.slope).abs() <= 1e-12;
    let feature = match (object_vertex, jaw_vertex) {
        (Some(vertex), true) => Feature::Vertices { vertex },
        (Some(vertex), false) if !parallel => {
            // The jaw edge direction (slope, 1) in (u, y); its normal toward +u.
            let normal = Vector2::new(1.0, -band.jaw.slope).normalize();
            Feature::JawEdge { normal, vertex }
        }
        _ => Feature::ObjectEdge {
            edge: band.object.edge,
        },
    };
    Candidate {
        point: po,
        gap,
        feature,
        touch,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[[f64; 2]]) -> Vec<Point2<f64>> {
        v.iter().map(|p| Point2::new(p[0], p[1])).collect()
    }

    #[test]
    fn flat_jaw_meets_a_square_face() {
        let square = pts(&[[1.0, -1.0], [3.0, -1.0], [3.0, 1.0], [1.0, 1.0]]);
        let jaw = pts(&[[-1.0, -0.5], [0.0, -0.5], [0.0, 0.5], [-1.0, 0.5]]);
        let c = close_jaw(&square, &jaw, 1e-6, 1e-9).unwrap();
        assert!((c.travel - 1.0).abs() < 1e-12);
        assert_eq!(c.touches.len(), 1);
        let t = c.touches[0];
        assert!((t.y_lo + 0.5).abs() < 1e-12 && (t.y_hi - 0.5).abs() < 1e-12);
        assert_eq!(c.strips.len(), 1);
        assert_eq!(c.strips[0].edge, 3);
    }

    #[test]
    fn a_wedge_tip_touches_an_edge_and_a_corner_touches_a_wedge_side() {
        let square = pts(&[[1.0, -1.0], [3.0, -1.0], [3.0, 1.0], [1.0, 1.0]]);
        // Tip at (0, 0.2): a jaw vertex on the object's left edge.
        let wedge = pts(&[[-1.0, -0.8], [0.0, 0.2], [-1.0, 1.2]]);
        let c = close_jaw(&square, &wedge, 1e-6, 1e-9).unwrap();
        assert!((c.travel - 1.0).abs() < 1e-12);
        assert_eq!(c.touches.len(), 1);
        assert_eq!(c.candidates.len(), 1);
        assert_eq!(c.candidates[0].feature, Feature::ObjectEdge { edge: 3 });
        // Tip below the square: the corner (1, -1) meets the wedge's upper side.
        let low = pts(&[[-1.0, -2.0], [0.0, -1.5], [-1.0, -0.5]]);
        let c = close_jaw(&square, &low, 1e-6, 1e-9).unwrap();
        // The side from (0, -1.5) to (-1, -0.5) is at u = -0.5 when y = -1: travel 1.5.
        assert!((c.travel - 1.5).abs() < 1e-12, "{}", c.travel);
        match c.candidates[0].feature {
            Feature::JawEdge { normal, vertex } => {
                assert_eq!(vertex, 0);
                assert!((normal - Vector2::new(1.0, 1.0).normalize()).norm() < 1e-12);
            }
            f => panic!("{f:?}"),
        }
    }

    #[test]
    fn disjoint_heights_miss() {
        let square = pts(&[[1.0, -1.0], [3.0, -1.0], [3.0, 1.0], [1.0, 1.0]]);
        let jaw = pts(&[[-1.0, 2.0], [0.0, 2.0], [0.0, 3.0], [-1.0, 3.0]]);
        assert!(close_jaw(&square, &jaw, 1e-6, 1e-9).is_none());
    }
}
