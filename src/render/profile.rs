//! The manufacturable effector profile of a contact solution: the contact surfaces joined into
//! one body with a backing, and the checks that it neither penetrates the object at any step nor
//! misses a contact point.
//!
//! Construction (all in the effector frame E):
//! 1. At every contact point `p = p_i^E[k]` find the object's outward normal `n` there (the
//!    tangent `d_i^E[k]` turned by +-90 degrees, the side that leaves snapshot `Psi^E[k]`).
//! 2. Backing band of each surface: for consecutive steps the convex hull of
//!    `p[k] - e n[k], p[k] + T n[k], p[k+1] - e n[k+1], p[k+1] + T n[k+1]`, plus a small
//!    `T`-wide block at every contact point (so steps where the point does not move still get
//!    material). `T` is the backing thickness, `e = T/4` reaches into the object so that step 4
//!    carves the exact object boundary.
//! 3. Bridge: with several contacts, the convex hull of all band points joins the surfaces.
//! 4. Body = union of bands and bridge minus the union of all snapshots `Psi^E[k]` (and of the
//!    obstacles mapped into E at every step, unless disabled): the thesis's Sec. 3.1.2 step 4
//!    ("subtract the composite shape"). Subtraction makes non-penetration hold by construction
//!    (up to the boolean engine's rounding), and because every contact point lies on its own
//!    snapshot's boundary and outside the others (constraint (2.3c)), it lies on the body's
//!    boundary.
//! 5. The largest connected region is kept, and another only where it holds a contact point
//!    the kept ones miss; [`ProfileReport::pieces`] says how many were kept (1 = one body).
//! 6. When that leaves several pieces (the object lies between the surfaces and reaches past
//!    the bridge), the bridge is grown (the bands' hull grown by `gT`, `g = 1, 2, 4, 8`) and
//!    step 4 redone until one piece remains: the grown rim runs round the object's end and
//!    joins the surfaces. Last resort: a block, the hull of the bands and every snapshot grown
//!    by `T` (the body may then enclose the composite as a hole, a sleeve). Fewest pieces win.
//!
//! The checks ([`check_profile`]) do not trust the construction: they sample the profile's
//! boundary and test it against every snapshot.
//!
//! Bounded work: before any Boolean operation the shapes to subtract (snapshots, and obstacles
//! that may be far larger than the scene, a wall or a floor) are clipped to the box that the
//! bands and every bridge of step 6 can reach (the bands and snapshots grown by `9 T`); only
//! that part can touch the body. [`effector_profile_until`] also polls a stop check between
//! the Boolean operations and the checks.

use nalgebra::{Point2, Vector2};

use super::contact::{contact_world, size_of, snapshot_effector};
use super::geom::{
    boundary_distance, bounds_of, clean_region, clip_to_box, convex_hull, difference, posed,
    signed_distance, Region,
};
use super::{ContactMotion, RenderError};
use crate::contact::ContactProblem;
use crate::geometry::{perp, Polygon};

/// A closed planar profile: one or more regions (outer boundary and holes), effector frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// The regions, largest first.
    pub regions: Vec<Region>,
}

impl Profile {
    /// A profile of one simple polygon.
    pub(crate) fn from_polygon(polygon: &Polygon) -> Profile {
        Profile {
            regions: vec![Region {
                outer: polygon.vertices().to_vec(),
                holes: Vec::new(),
            }],
        }
    }

    /// The total area.
    pub fn area(&self) -> f64 {
        self.regions.iter().map(Region::area).sum()
    }

    /// Every boundary loop of every region.
    pub fn loops(&self) -> impl Iterator<Item = &[Point2<f64>]> {
        self.regions.iter().flat_map(|r| r.loops())
    }

    /// Whether `p` is inside the profile.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        self.regions.iter().any(|r| r.contains(p))
    }

    /// The distance from `p` to the profile's boundary.
    pub fn boundary_distance(&self, p: &Point2<f64>) -> f64 {
        self.loops()
            .map(|l| boundary_distance(l, p))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Settings of the profile construction and checks.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileOptions {
    /// Backing thickness `T` (effector-frame units). Default `None`: 20% of the surfaces' size
    /// (bounding diagonal), at least 3% of the scene's (surfaces and snapshots).
    pub thickness: Option<f64>,
    /// Check tolerance (units). Default `None`: `1e-6` times the scene size, which covers the
    /// boolean engine's integer snapping.
    pub tolerance: Option<f64>,
    /// Points sampled inside every profile edge for the penetration check (besides its
    /// vertices). Default 8.
    pub edge_samples: usize,
    /// Also subtract the obstacles mapped into E at every step. Default true.
    pub subtract_obstacles: bool,
}

impl Default for ProfileOptions {
    fn default() -> Self {
        Self {
            thickness: None,
            tolerance: None,
            edge_samples: 8,
            subtract_obstacles: true,
        }
    }
}

/// What the checks found.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileReport {
    /// The tolerance used.
    pub tolerance: f64,
    /// The backing thickness used (0 when the profile was not built here).
    pub thickness: f64,
    /// The smallest signed distance from a sampled profile boundary point to an object
    /// snapshot `Psi^E[k]` (negative: inside it), or minus the depth of a snapshot vertex
    /// inside the profile; `+inf` when nothing is near.
    pub min_signed_distance: f64,
    /// The step `k` where `min_signed_distance` occurs (for a gripper's jaw, the object).
    pub worst_step: usize,
    /// What `worst_step` and the second index of `worst_contact` count: `"step"` for a
    /// contact effector's profile, `"object"` for a gripper's jaw.
    pub index_name: &'static str,
    /// True when `min_signed_distance >= -tolerance`.
    pub no_penetration: bool,
    /// The largest distance from a contact point `p_i^E[k]` to the profile boundary.
    pub max_contact_gap: f64,
    /// The contact `(i, k)` where `max_contact_gap` occurs.
    pub worst_contact: (usize, usize),
    /// True when `max_contact_gap <= tolerance`.
    pub touches_all_contacts: bool,
    /// The number of connected regions of the profile (1 = one body).
    pub pieces: usize,
    /// The number of holes in those regions. The body is the bands minus the snapshots, so a
    /// hole is part of the composite shape enclosed by the body (a sleeve, step 6): in the
    /// plane the object can neither enter nor leave such an effector.
    pub holes: usize,
}

impl ProfileReport {
    /// Both checks passed and the profile is one body.
    pub fn passed(&self) -> bool {
        self.no_penetration && self.touches_all_contacts && self.pieces == 1
    }
}

impl std::fmt::Display for ProfileReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "profile: {} piece(s); non-penetration {} (min signed distance {:.3e} at {} {}); contacts {} (max gap {:.3e} at contact {} {} {}); tolerance {:.1e}",
            self.pieces,
            if self.no_penetration { "ok" } else { "VIOLATED" },
            self.min_signed_distance,
            self.index_name,
            self.worst_step,
            if self.touches_all_contacts { "all touched" } else { "MISSED" },
            self.max_contact_gap,
            self.worst_contact.0,
            self.index_name,
            self.worst_contact.1,
            self.tolerance
        )?;
        if self.holes > 0 {
            write!(
                f,
                "; the body encloses the object in {} hole(s) (a sleeve: in the plane the object cannot enter or leave it)",
                self.holes
            )?;
        }
        Ok(())
    }
}

fn positive(name: &'static str, value: f64) -> Result<f64, RenderError> {
    if value > 0.0 && value.is_finite() {
        Ok(value)
    } else {
        Err(RenderError::BadParameter { name, value })
    }
}

/// Builds the effector profile of a contact solution (construction in the module docs) and
/// checks it.
///
/// # Errors
/// [`RenderError::Mismatch`] when `motion` does not match `problem`;
/// [`RenderError::BadParameter`] for a non-positive thickness or tolerance;
/// [`RenderError::EmptyProfile`] when nothing is left after subtracting the object.
pub fn effector_profile(
    problem: &ContactProblem,
    motion: &ContactMotion,
    options: &ProfileOptions,
) -> Result<(Profile, ProfileReport), RenderError> {
    effector_profile_until(problem, motion, options, &|| false)
}

/// [`effector_profile`] that gives up when `stop` returns true (it is asked between the
/// Boolean operations and before the checks: Ctrl-C, a time limit).
///
/// # Errors
/// As [`effector_profile`], and [`RenderError::Stopped`] when `stop` said so.
pub fn effector_profile_until(
    problem: &ContactProblem,
    motion: &ContactMotion,
    options: &ProfileOptions,
    stop: &dyn Fn() -> bool,
) -> Result<(Profile, ProfileReport), RenderError> {
    let check_stop = || {
        if stop() {
            Err(RenderError::Stopped("effector profile"))
        } else {
            Ok(())
        }
    };
    motion.validate(problem)?;
    let n = problem.steps.len();
    let snaps: Vec<_> = (0..n)
        .map(|k| snapshot_effector(problem, motion, k))
        .collect();
    let mut all = snaps.clone();
    all.extend(motion.surfaces.iter().cloned());
    let size = size_of(&all);
    let surfaces_size = size_of(&motion.surfaces);
    let t = positive(
        "thickness",
        options
            .thickness
            .unwrap_or((0.2 * surfaces_size).max(0.03 * size)),
    )?;
    let tol = positive("tolerance", options.tolerance.unwrap_or(1e-6 * size))?;
    let e = 0.25 * t;
    let probe = 1e-3 * t;

    let mut pieces: Vec<Vec<Point2<f64>>> = Vec::new();
    let mut band_points = Vec::new();
    for (i, surface) in motion.surfaces.iter().enumerate() {
        let normals: Vec<Vector2<f64>> = (0..n)
            .map(|k| {
                let (_, d_w) = contact_world(problem, k, i);
                let d = motion.effector[k].inverse_transform_vector(&d_w);
                let nrm = perp(&d).normalize();
                let p = surface[k];
                // Outward: the side of the tangent line that leaves snapshot k.
                if signed_distance(&snaps[k], &(p + nrm * probe))
                    >= signed_distance(&snaps[k], &(p - nrm * probe))
                {
                    nrm
                } else {
                    -nrm
                }
            })
            .collect();
        for k in 0..n {
            let (p, nr) = (surface[k], normals[k]);
            let tan = perp(&nr) * (0.5 * t);
            let block = [
                p - nr * e - tan,
                p - nr * e + tan,
                p + nr * t + tan,
                p + nr * t - tan,
            ];
            pieces.push(convex_hull(&block));
            band_points.extend_from_slice(&[p - nr * e, p + nr * t]);
            if k + 1 < n {
                let (q, nq) = (surface[k + 1], normals[k + 1]);
                let quad = convex_hull(&[p - nr * e, p + nr * t, q - nq * e, q + nq * t]);
                if quad.len() >= 3 {
                    pieces.push(quad);
                }
            }
        }
    }
    if motion.surfaces.len() > 1 {
        let hull = convex_hull(&band_points);
        if hull.len() >= 3 {
            pieces.push(hull);
        }
    }
    // Every piece and bridge below lies within the bands and snapshots grown by 8 T (the
    // largest bridge); clip what is subtracted to that box grown by one T more.
    let reach = 9.0 * t;
    let (lo, hi) = bounds_of(band_points.iter().chain(snaps.iter().flatten()))
        .ok_or_else(|| RenderError::EmptyProfile("no contact points".to_string()))?;
    let (lo, hi) = (
        lo - Vector2::new(reach, reach),
        hi + Vector2::new(reach, reach),
    );
    let mut remove: Vec<Vec<Point2<f64>>> = Vec::new();
    let mut subtract = |l: Vec<Point2<f64>>| {
        let c = clip_to_box(&l, &lo, &hi);
        if c.len() >= 3 {
            remove.push(c);
        }
    };
    snaps.iter().cloned().for_each(&mut subtract);
    if options.subtract_obstacles {
        for e_k in &motion.effector {
            let inv = e_k.inverse();
            problem
                .obstacles
                .iter()
                .for_each(|o| subtract(posed(o, &inv)));
        }
    }
    check_stop()?;
    let mut kept = carve(&pieces, &remove, &motion.surfaces, size, tol)?;
    if kept.len() > 1 {
        // The object separates the surfaces inside the bridge hull (it lies between them and
        // reaches past the hull). Grow the bridge, the hull of the bands grown by g T for
        // g = 1, 2, 4, 8, until its rim reaches round the object; last, a block: the hull of the
        // bands and every snapshot grown by T. The body may then enclose part of the composite
        // as a hole (a sleeve).
        let grown = |pts: &[Point2<f64>], by: f64| -> Vec<Point2<f64>> {
            let corners: Vec<Point2<f64>> = convex_hull(pts)
                .iter()
                .flat_map(|p| {
                    [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                        .map(|(sx, sy)| p + Vector2::new(sx * by, sy * by))
                })
                .collect();
            convex_hull(&corners)
        };
        let mut all_pts = band_points.clone();
        all_pts.extend(snaps.iter().flatten().copied());
        let bridges = [1.0, 2.0, 4.0, 8.0]
            .map(|g| grown(&band_points, g * t))
            .into_iter()
            .chain(std::iter::once(grown(&all_pts, t)));
        for bridge in bridges {
            check_stop()?;
            let mut with = pieces.clone();
            with.push(bridge);
            let candidate = carve(&with, &remove, &motion.surfaces, size, tol)?;
            if candidate.len() < kept.len() {
                kept = candidate;
            }
            if kept.len() == 1 {
                break;
            }
        }
    }
    check_stop()?;
    let profile = Profile { regions: kept };
    let mut report = check_profile(problem, motion, &profile, tol, options.edge_samples)?;
    report.thickness = t;
    Ok((profile, report))
}

/// `pieces` minus `remove`, cleaned, largest first; the main body is kept, and further pieces
/// only where they hold a contact the others miss.
fn carve(
    pieces: &[Vec<Point2<f64>>],
    remove: &[Vec<Point2<f64>>],
    surfaces: &[Vec<Point2<f64>>],
    size: f64,
    tol: f64,
) -> Result<Vec<Region>, RenderError> {
    // Booleans may leave vertices a hair apart (the engine's grid is ~1e-12 of the size);
    // merge those so that exports (f32 STL, cutters) see clean loops.
    let mut regions: Vec<Region> = difference(pieces, remove)
        .iter()
        .filter_map(|r| clean_region(r, 1e-9 * size))
        .collect();
    regions.sort_by(|a, b| b.area().total_cmp(&a.area()));
    if regions.is_empty() {
        return Err(RenderError::EmptyProfile(
            "the backing bands lie entirely inside the object snapshots".to_string(),
        ));
    }
    let mut kept: Vec<Region> = Vec::new();
    for r in regions {
        let needed = kept.is_empty()
            || surfaces.iter().flatten().any(|p| {
                let here = r.loops().any(|l| boundary_distance(l, p) <= tol);
                let elsewhere = kept
                    .iter()
                    .any(|q| q.loops().any(|l| boundary_distance(l, p) <= tol));
                here && !elsewhere
            });
        if needed {
            kept.push(r);
        }
    }
    Ok(kept)
}

/// Checks a profile against a contact solution: every profile vertex and `edge_samples` points
/// inside every edge against every snapshot `Psi^E[k]` (signed distance `>= -tolerance`), every
/// snapshot vertex against the profile (not inside it deeper than the tolerance), and every
/// contact point `p_i^E[k]` within `tolerance` of the profile boundary.
///
/// # Errors
/// [`RenderError::Mismatch`] when `motion` does not match `problem`;
/// [`RenderError::BadParameter`] for a non-positive tolerance.
pub fn check_profile(
    problem: &ContactProblem,
    motion: &ContactMotion,
    profile: &Profile,
    tolerance: f64,
    edge_samples: usize,
) -> Result<ProfileReport, RenderError> {
    motion.validate(problem)?;
    let tol = positive("tolerance", tolerance)?;
    let n = problem.steps.len();
    let snaps: Vec<_> = (0..n)
        .map(|k| snapshot_effector(problem, motion, k))
        .collect();
    let contacts = motion
        .surfaces
        .iter()
        .enumerate()
        .flat_map(|(i, s)| s.iter().enumerate().map(move |(k, p)| (i, k, *p)));
    Ok(check_against(
        profile,
        &snaps,
        contacts,
        tol,
        edge_samples,
        "step",
    ))
}

/// The checks of [`check_profile`] against arbitrary shapes: `shapes[k]` (simple loops, indexed
/// like steps, or like objects for a jaw) and contact points `(i, k, p)`; `index_name` names
/// what `k` counts in the report.
pub(crate) fn check_against(
    profile: &Profile,
    shapes: &[Vec<Point2<f64>>],
    contacts: impl Iterator<Item = (usize, usize, Point2<f64>)>,
    tol: f64,
    edge_samples: usize,
    index_name: &'static str,
) -> ProfileReport {
    let mut samples = Vec::new();
    for l in profile.loops() {
        let m = l.len();
        for j in 0..m {
            let (a, b) = (l[j], l[(j + 1) % m]);
            for s in 0..=edge_samples {
                let u = s as f64 / (edge_samples + 1) as f64;
                samples.push(a + (b - a) * u);
            }
        }
    }
    let (mut min_sd, mut worst_step) = (f64::INFINITY, 0);
    for (k, shape) in shapes.iter().enumerate() {
        for q in &samples {
            let d = signed_distance(shape, q);
            if d < min_sd {
                (min_sd, worst_step) = (d, k);
            }
        }
        // A shape vertex inside the profile is a penetration the edge samples may miss.
        for v in shape {
            if profile.contains(v) {
                let d = -profile.boundary_distance(v);
                if d < min_sd {
                    (min_sd, worst_step) = (d, k);
                }
            }
        }
    }
    let (mut max_gap, mut worst_contact) = (0.0_f64, (0, 0));
    for (i, k, p) in contacts {
        let g = profile.boundary_distance(&p);
        if g > max_gap {
            (max_gap, worst_contact) = (g, (i, k));
        }
    }
    ProfileReport {
        tolerance: tol,
        thickness: 0.0,
        min_signed_distance: min_sd,
        worst_step,
        index_name,
        no_penetration: min_sd >= -tol,
        max_contact_gap: max_gap,
        worst_contact,
        touches_all_contacts: max_gap <= tol,
        pieces: profile.regions.len(),
        holes: profile.regions.iter().map(|r| r.holes.len()).sum(),
    }
}
