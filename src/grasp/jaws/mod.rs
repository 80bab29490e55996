//! Jaw shapes from a grasp solution, thesis Sec. 3.1.2 steps 1-4, and their check.
//!
//! For each jaw `j`, in its own frame `E_j` (the file contract: jaw 0's frame is the effector
//! frame moved by `-gamma/2` along its x axis, jaw 1's by `+gamma/2`; jaw 0 closes along `+x`,
//! jaw 1 along `-x`):
//! 1. the contact points `p_i^{E_j}[k]`, all `k`, `i in M_j[k]`, sorted by their vertical
//!    coordinate `y` (near-equal `y`, within `1e-9` of the objects' size, ordered by `x` so
//!    the chain cannot fold back);
//! 2. the jaw's body is added behind them: the chain is extended by `margin` below the lowest
//!    and above the highest contact (vertical segments), and closed by a straight back at
//!    `thickness` behind the contact furthest back (jaw 0's material lies on its `-x` side,
//!    away from the objects it closes on; jaw 1's on `+x`);
//! 3. these points form a polygon: the front chain is a function of `y` and the back is a
//!    vertical segment behind all of it, so the polygon is simple and every horizontal line
//!    meets it in one interval;
//! 4. the composite swept shape `U_k ~Psi^{E_j}[k]` (Sec. 3.3; see [`check`] for the sweep
//!    length) is subtracted.
//!
//! Components. The difference can fall apart when a swept object reaches behind the back and
//! cuts the jaw through. A swept object is closed along the closing direction (a point in it
//! stays in it when moved further along `u_j`, up to the sweep's far end, which lies beyond
//! the jaw), so every free point of the jaw connects, against the closing direction, to the
//! back. Hence if the first difference has more than one component of non-negligible area,
//! the back is moved behind every object whose vertical extent meets the jaw's (plus
//! `thickness`) and the difference is taken again: then the back strip is free and the jaw is
//! connected. (This guarantee needs sweeps reaching past the jaw, the default; with a short
//! `sweep_length` an object's sweep can end between a contact and the back, and a front that
//! is a function of height cannot go around it: the check then reports untouched contacts.)
//! Of the components left (slivers below the area tolerance aside), the one
//! touching the most contacts is kept, ties going to the larger area; the discarded area is
//! reported. A jaw with a single contact is a `thickness` by `2 margin` block behind it (minus
//! the sweeps), no special case needed.
//!
//! Every jaw built is then checked with [`check::check_jaw`]; a failed check is reported in
//! [`JawShape::check`], not as an error (the shape is still the best this method gives).

pub mod check;

use nalgebra::Point2;
use thiserror::Error;

use crate::geometry::boolean::{self, Region};
use crate::geometry::sweep::SweepError;
use crate::geometry::{Polygon, PolygonError};
use crate::grasp::config::ObjectGrasp;
use crate::grasp::problem::{GraspProblem, Jaw};

pub use check::{
    boundary_distance, check_jaw, jaw_contacts, object_in_jaw, object_size, swept_objects,
    validate_grasps, ContactTouch, JawCheck, JawContactPoint,
};

/// Errors of jaw construction and checking.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum JawError {
    /// Not one grasp per object.
    #[error("expected {expected} grasps (one per object), got {got}")]
    GraspCount {
        /// The number of objects.
        expected: usize,
        /// The number of grasps given.
        got: usize,
    },
    /// A grasp's `t` does not have one entry per contact.
    #[error("object {object}: expected {expected} edge positions t, got {got}")]
    ContactCount {
        /// The object index.
        object: usize,
        /// Its number of contacts.
        expected: usize,
        /// The number of `t` given.
        got: usize,
    },
    /// A grasp has a non-finite pose, opening or `t`.
    #[error("object {0}: the grasp has a non-finite value")]
    NonFinite(usize),
    /// A setting resolves to a non-finite or non-positive length (negative for the margin).
    #[error("jaw setting `{0}` must resolve to a finite positive length")]
    BadSetting(&'static str),
    /// No contact belongs to this jaw, so there is nothing to shape it from.
    #[error("jaw {0} has no contacts")]
    NoContacts(usize),
    /// Sweeping an object failed.
    #[error("jaw {jaw}: sweeping object {object}: {source}")]
    Sweep {
        /// The jaw index.
        jaw: usize,
        /// The object index.
        object: usize,
        /// The sweep's error.
        #[source]
        source: SweepError,
    },
    /// Nothing of the jaw is left after subtracting the swept objects.
    #[error("jaw {0}: nothing is left after subtracting the swept objects")]
    Empty(usize),
    /// A polygon (the jaw, or an object placed in a jaw frame) is not simple.
    #[error("jaw {jaw}: {source}")]
    Polygon {
        /// The jaw index.
        jaw: usize,
        /// Why the polygon is invalid.
        #[source]
        source: PolygonError,
    },
}

/// A length given outright or relative to the objects' size ([`object_size`]: the largest
/// bounding-box diagonal of the object polygons).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Extent {
    /// This length, in the problem's units.
    Absolute(f64),
    /// This factor times the objects' size.
    Relative(f64),
}

impl Extent {
    /// The length for objects of size `size`.
    pub(crate) fn resolve(self, size: f64) -> f64 {
        match self {
            Extent::Absolute(v) => v,
            Extent::Relative(f) => f * size,
        }
    }
}

/// Settings of [`build_jaws`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawSettings {
    /// Depth of jaw material behind the contact furthest back (step 2). Default
    /// `Relative(0.25)`: a quarter of the objects' size.
    pub thickness: Extent,
    /// How far the jaw extends below its lowest and above its highest contact (step 2).
    /// Default `Relative(0.05)`.
    pub margin: Extent,
    /// Length tolerance of the check (contact gap, penetration depth; the area tolerance is
    /// this times the objects' size). Default `Relative(1e-6)`: well above `i_overlay`'s
    /// snapping (about `1e-12` of the bounds) and an NLP's constraint tolerance.
    pub tolerance: Extent,
    /// The sweep length of step 4 and of the check (see [`check`]). Default `None`: long
    /// enough to reach past the whole jaw (the most conservative choice).
    pub sweep_length: Option<f64>,
}

impl Default for JawSettings {
    fn default() -> Self {
        Self {
            thickness: Extent::Relative(0.25),
            margin: Extent::Relative(0.05),
            tolerance: Extent::Relative(1e-6),
            sweep_length: None,
        }
    }
}

/// One jaw's shape, in its own frame `E_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct JawShape {
    /// Which jaw.
    pub jaw: Jaw,
    /// The jaw polygon (counter-clockwise), jaw frame.
    pub polygon: Polygon,
    /// The same vertices as plain pairs, as written to `solution.json`'s `jaws`.
    pub vertices: Vec<[f64; 2]>,
    /// The jaw's back, as an `x` coordinate of its frame (after any deepening, see the module
    /// docs).
    pub back_x: f64,
    /// The area of the components of the difference that were discarded (0 when connected).
    pub discarded_area: f64,
    /// The check: which contacts it touches and whether it penetrates any object.
    pub check: JawCheck,
}

impl JawShape {
    /// The contacts `(object k, contact i)` this jaw touches (within the tolerance).
    pub fn touched_contacts(&self) -> Vec<(usize, usize)> {
        self.check
            .contacts
            .iter()
            .filter(|c| c.touches)
            .map(|c| (c.object, c.contact))
            .collect()
    }
}

/// Builds and checks both jaws from one gripper configuration per object (Sec. 3.1.2).
///
/// # Errors
/// [`JawError::GraspCount`], [`JawError::ContactCount`], [`JawError::NonFinite`] for
/// inconsistent grasps; [`JawError::BadSetting`]; [`JawError::NoContacts`] when a jaw has no
/// contact at all; [`JawError::Empty`] when the sweeps consume the whole jaw; sweep and
/// polygon errors (not expected for valid input).
pub fn build_jaws(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    settings: &JawSettings,
) -> Result<[JawShape; 2], JawError> {
    validate_grasps(problem, grasps)?;
    let size = object_size(problem);
    let thickness = settings.thickness.resolve(size);
    let margin = settings.margin.resolve(size);
    let tolerance = settings.tolerance.resolve(size);
    if !(thickness.is_finite() && thickness > 0.0) {
        return Err(JawError::BadSetting("thickness"));
    }
    if !(margin.is_finite() && margin >= 0.0) {
        return Err(JawError::BadSetting("margin"));
    }
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(JawError::BadSetting("tolerance"));
    }
    if settings
        .sweep_length
        .is_some_and(|l| !(l.is_finite() && l >= 0.0))
    {
        return Err(JawError::BadSetting("sweep_length"));
    }
    let lengths = Lengths {
        size,
        thickness,
        margin,
        tolerance,
        sweep_length: settings.sweep_length,
    };
    Ok([
        build_jaw(problem, grasps, Jaw::Zero, &lengths)?,
        build_jaw(problem, grasps, Jaw::One, &lengths)?,
    ])
}

/// The resolved settings.
struct Lengths {
    size: f64,
    thickness: f64,
    margin: f64,
    tolerance: f64,
    sweep_length: Option<f64>,
}

fn build_jaw(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaw: Jaw,
    len: &Lengths,
) -> Result<JawShape, JawError> {
    let j = jaw.index();
    // The closing coordinate u = s x grows along the closing direction; material lies at
    // smaller u.
    let s = jaw.closing_sign();
    let contacts = jaw_contacts(problem, grasps, jaw);
    if contacts.is_empty() {
        return Err(JawError::NoContacts(j));
    }
    let front = front_chain(&contacts, len.size * 1e-9);
    let y_lo = front[0].y - len.margin;
    let y_hi = front[front.len() - 1].y + len.margin;
    let u_front_max = front
        .iter()
        .map(|p| s * p.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let u_front_min = front.iter().map(|p| s * p.x).fold(f64::INFINITY, f64::min);

    // Step 4's subtrahend, reaching past the whole front (any jaw point has u <= u_front_max).
    let sweeps = swept_objects(problem, grasps, jaw, u_front_max, len.sweep_length)?;
    let clip = boolean::union(
        &sweeps
            .iter()
            .map(|p| p.vertices().to_vec())
            .collect::<Vec<_>>(),
    );
    let area_tolerance = len.tolerance * len.size;

    let mut back_u = u_front_min - len.thickness;
    let mut regions = jaw_minus_sweeps(&front, s * back_u, y_lo, y_hi, &clip);
    let significant = regions.iter().filter(|r| r.area() > area_tolerance).count();
    if significant > 1 {
        // Move the back behind every object that could cut through it (module docs).
        let behind = (0..problem.objects.len())
            .map(|k| object_in_jaw(problem, grasps, jaw, k))
            .collect::<Result<Vec<_>, _>>()?
            .iter()
            .filter(|p| {
                let (lo, hi) = p.bounds();
                hi.y >= y_lo && lo.y <= y_hi
            })
            .flat_map(|p| p.vertices().iter().map(|v| s * v.x).collect::<Vec<_>>())
            .fold(back_u, f64::min);
        back_u = behind - len.thickness;
        regions = jaw_minus_sweeps(&front, s * back_u, y_lo, y_hi, &clip);
    }

    let total: f64 = boolean::total_area(&regions);
    let touched = |r: &Region| {
        contacts
            .iter()
            .filter(|c| check::region_boundary_distance(&c.p_e, r) <= len.tolerance)
            .count()
    };
    let best = regions
        .iter()
        .filter(|r| r.area() > area_tolerance)
        .max_by(|a, b| {
            touched(a)
                .cmp(&touched(b))
                .then(a.area().total_cmp(&b.area()))
        })
        .ok_or(JawError::Empty(j))?;
    let discarded_area = (total - best.area()).max(0.0);
    let polygon =
        Polygon::new(best.outer.clone()).map_err(|source| JawError::Polygon { jaw: j, source })?;
    let vertices = polygon.vertices().iter().map(|v| [v.x, v.y]).collect();
    let check = check_jaw(
        problem,
        grasps,
        jaw,
        &polygon,
        len.tolerance,
        len.sweep_length,
    )?;
    Ok(JawShape {
        jaw,
        polygon,
        vertices,
        back_x: s * back_u,
        discarded_area,
        check,
    })
}

/// Step 1: the contact points sorted by `y`; points within `eps` in `y` are ordered by `x`
/// (so collinear runs do not fold back), and points within `eps` of the previous one dropped.
fn front_chain(contacts: &[JawContactPoint], eps: f64) -> Vec<Point2<f64>> {
    let mut pts: Vec<Point2<f64>> = contacts.iter().map(|c| c.p_e).collect();
    pts.sort_by(|a, b| a.y.total_cmp(&b.y));
    // Group near-equal y, then order each group by x.
    let mut start = 0;
    while start < pts.len() {
        let mut end = start + 1;
        while end < pts.len() && pts[end].y - pts[end - 1].y <= eps {
            end += 1;
        }
        pts[start..end].sort_by(|a, b| a.x.total_cmp(&b.x));
        start = end;
    }
    let mut out: Vec<Point2<f64>> = Vec::with_capacity(pts.len());
    for p in pts {
        if out.last().is_none_or(|q| (p - q).norm() > eps) {
            out.push(p);
        }
    }
    out
}

/// Steps 2-4: the outline of front chain, margins and back at `back_x`, minus `clip`.
fn jaw_minus_sweeps(
    front: &[Point2<f64>],
    back_x: f64,
    y_lo: f64,
    y_hi: f64,
    clip: &[Region],
) -> Vec<Region> {
    let first = front[0];
    let last = front[front.len() - 1];
    let mut outline = Vec::with_capacity(front.len() + 4);
    if y_lo < first.y {
        outline.push(Point2::new(first.x, y_lo));
    }
    outline.extend_from_slice(front);
    if y_hi > last.y {
        outline.push(Point2::new(last.x, y_hi));
    }
    outline.push(Point2::new(back_x, y_hi));
    outline.push(Point2::new(back_x, y_lo));
    let body = boolean::union(&[outline]);
    boolean::difference(&body, clip)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(object: usize, x: f64, y: f64) -> JawContactPoint {
        JawContactPoint {
            object,
            contact: 0,
            p_e: Point2::new(x, y),
        }
    }

    #[test]
    fn front_chain_sorts_by_height_and_orders_ties_by_x() {
        let c = [
            pt(0, 0.5, 1.0),
            pt(1, 0.0, -1.0),
            pt(2, 1.0, 0.0),
            pt(3, 0.2, 0.0),
        ];
        let f = front_chain(&c, 1e-9);
        let ys: Vec<f64> = f.iter().map(|p| p.y).collect();
        assert_eq!(ys, vec![-1.0, 0.0, 0.0, 1.0]);
        assert_eq!(f[1].x, 0.2);
        assert_eq!(f[2].x, 1.0);
    }

    #[test]
    fn front_chain_drops_repeated_points() {
        let c = [pt(0, 0.0, 0.0), pt(1, 0.0, 0.0), pt(2, 0.0, 1.0)];
        assert_eq!(front_chain(&c, 1e-9).len(), 2);
    }

    #[test]
    fn single_point_outline_is_a_block() {
        let regions = jaw_minus_sweeps(&[Point2::new(0.0, 0.0)], -0.5, -0.1, 0.1, &[]);
        assert_eq!(regions.len(), 1);
        assert!((regions[0].area() - 0.1).abs() < 1e-12);
    }

    #[test]
    fn extent_resolves() {
        assert_eq!(Extent::Absolute(2.0).resolve(10.0), 2.0);
        assert_eq!(Extent::Relative(0.5).resolve(10.0), 5.0);
    }
}
