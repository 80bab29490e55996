//! The geometry both jaw construction and verification need: the contacts of a jaw in its
//! frame, the objects swept along the jaw's closing direction (thesis Sec. 3.3), and the check
//! of a jaw polygon against them (touching its contacts, penetrating no object at any grasp,
//! at rest or while closing).
//!
//! Sweeps. In jaw `j`'s frame `E_j` the object `k` sits at `object_pose_in_jaw` when grasped;
//! before the jaw closed it was further along the jaw's closing direction `u_j = s_j x`
//! (`s_0 = +1`, `s_1 = -1`), so the region it covers while the jaw closes is the object swept
//! along `u_j` (jaw 0: toward `+x`, jaw 1: toward `-x`). By default (`sweep_length: None`)
//! the sweep length is chosen so the swept shape reaches past every point of interest (the
//! jaw's contacts and, when checking a given jaw, its vertices) by one object size: the fully
//! open jaw is then beyond anything the jaw material could touch, any longer sweep gives the
//! same answer, and the check is the most conservative one. `Some(L)` sweeps every object by
//! exactly `L` (a gripper whose jaws open by `L` more than at the grasp; pass the NLP's sweep
//! length `L_s` to check against exactly what it enforced).

use std::sync::Arc;

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use super::JawError;
use crate::geometry::boolean::{self, Region};
use crate::geometry::composite::{Composite, Member};
use crate::geometry::sweep::sweep;
use crate::geometry::{Polygon, Pose};
use crate::grasp::config::{contact_in_jaw, object_pose_in_jaw, ObjectGrasp};
use crate::grasp::problem::{GraspProblem, Jaw};

/// One contact of a jaw, seen in that jaw's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JawContactPoint {
    /// The object index `k`.
    pub object: usize,
    /// The contact index `i` on that object.
    pub contact: usize,
    /// `p_i^{E_j}[k]`, the contact point in the jaw's frame.
    pub p_e: Point2<f64>,
}

/// How one contact meets a jaw polygon.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactTouch {
    /// The object index `k`.
    pub object: usize,
    /// The contact index `i` on that object.
    pub contact: usize,
    /// The contact point in the jaw's frame.
    pub point: [f64; 2],
    /// Distance from the contact point to the jaw polygon's boundary (0 when it touches).
    pub gap: f64,
    /// Whether `gap` is within the tolerance.
    pub touches: bool,
}

/// The check of one jaw polygon against the grasps (all areas in the jaw frame's units
/// squared, lengths in its units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct JawCheck {
    /// The jaw index, 0 or 1.
    pub jaw: usize,
    /// Every contact of this jaw over all objects, with its gap to the jaw boundary.
    pub contacts: Vec<ContactTouch>,
    /// The largest gap between a contact point and the jaw's boundary.
    pub max_contact_gap: f64,
    /// The largest area shared by the jaw and an object at its grasp (over objects `k`).
    pub max_object_overlap: f64,
    /// The largest area shared by the jaw and an object swept along the closing motion.
    pub max_sweep_overlap: f64,
    /// The deepest a jaw vertex reaches into a swept object, or a swept object's vertex into
    /// the jaw (0 when none is inside).
    pub max_penetration_depth: f64,
    /// The length tolerance used (contact gap, depth).
    pub tolerance: f64,
    /// The area tolerance used (overlaps): `tolerance` times the objects' size.
    pub area_tolerance: f64,
    /// The objects' size ([`object_size`]).
    pub size: f64,
    /// True when every contact touches and no overlap or depth exceeds its tolerance.
    pub passed: bool,
}

impl JawCheck {
    /// The worst violation in length units: the largest of the contact gap, the depth, and the
    /// overlap areas divided by the objects' size (a sliver's width) that exceed the tolerance
    /// (0 exactly when the check passes).
    pub fn worst_violation(&self) -> f64 {
        let area_as_length = self.max_object_overlap.max(self.max_sweep_overlap) / self.size;
        [
            self.max_contact_gap,
            self.max_penetration_depth,
            area_as_length,
        ]
        .into_iter()
        .fold(
            0.0_f64,
            |w, v| if v > self.tolerance { w.max(v) } else { w },
        )
    }
}

/// The objects' size: the largest bounding-box diagonal of the object polygons (object
/// frames). Relative settings and tolerances are scaled by it. Never below `f64::MIN_POSITIVE`.
pub fn object_size(problem: &GraspProblem) -> f64 {
    problem
        .objects
        .iter()
        .map(|o| {
            let (lo, hi) = o.object.polygon.bounds();
            (hi - lo).norm()
        })
        .fold(f64::MIN_POSITIVE, f64::max)
}

/// Checks that there is one grasp per object and one `t` per contact, all finite.
///
/// # Errors
/// [`JawError::GraspCount`], [`JawError::ContactCount`], [`JawError::NonFinite`].
pub fn validate_grasps(problem: &GraspProblem, grasps: &[ObjectGrasp]) -> Result<(), JawError> {
    if grasps.len() != problem.objects.len() {
        return Err(JawError::GraspCount {
            expected: problem.objects.len(),
            got: grasps.len(),
        });
    }
    for (k, (o, g)) in problem.objects.iter().zip(grasps).enumerate() {
        if g.t.len() != o.object.contacts.len() {
            return Err(JawError::ContactCount {
                object: k,
                expected: o.object.contacts.len(),
                got: g.t.len(),
            });
        }
        let e = g.effector;
        if ![e.x, e.y, e.theta, g.opening]
            .iter()
            .chain(&g.t)
            .all(|v| v.is_finite())
        {
            return Err(JawError::NonFinite(k));
        }
    }
    Ok(())
}

/// Every contact `i in M_j[k]` of `jaw` over all objects `k`, as `p_i^{E_j}[k]`, in object
/// then contact order. Assumes [`validate_grasps`] passed.
pub fn jaw_contacts(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaw: Jaw,
) -> Vec<JawContactPoint> {
    let mut out = Vec::new();
    for (k, (o, g)) in problem.objects.iter().zip(grasps).enumerate() {
        for (i, c) in o.object.contacts.iter().enumerate() {
            if c.jaw == jaw {
                out.push(JawContactPoint {
                    object: k,
                    contact: i,
                    p_e: contact_in_jaw(o, g, i),
                });
            }
        }
    }
    out
}

/// Object `k`'s polygon placed in `jaw`'s frame at its grasp, `Psi^{E_j}[k]`.
///
/// # Errors
/// [`JawError::Polygon`] only if the rigid transform breaks validity (it does not for finite
/// poses).
pub fn object_in_jaw(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaw: Jaw,
    k: usize,
) -> Result<Polygon, JawError> {
    let o = &problem.objects[k];
    let pose: Pose = object_pose_in_jaw(o, &grasps[k], jaw);
    let verts = o
        .object
        .polygon
        .vertices()
        .iter()
        .map(|v| pose.transform_point(v))
        .collect();
    Polygon::new(verts).map_err(|source| JawError::Polygon {
        jaw: jaw.index(),
        source,
    })
}

/// Every object swept along `jaw`'s closing direction in its frame, `~Psi^{E_j}[k]` for all
/// `k` (Sec. 3.3): by `sweep_length` when given, else each long enough to reach
/// `reach + size` along the closing coordinate `u = s_j x`, where `size` is [`object_size`].
/// Pass as `reach` the largest `u` of anything to be tested against the sweeps.
///
/// # Errors
/// [`JawError::Sweep`] if a sweep fails (non-finite input), [`JawError::Polygon`].
pub fn swept_objects(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaw: Jaw,
    reach: f64,
    sweep_length: Option<f64>,
) -> Result<Vec<Polygon>, JawError> {
    let s = jaw.closing_sign();
    let size = object_size(problem);
    let direction = Vector2::new(s, 0.0);
    (0..problem.objects.len())
        .map(|k| {
            let placed = object_in_jaw(problem, grasps, jaw, k)?;
            let u_min = placed
                .vertices()
                .iter()
                .map(|v| s * v.x)
                .fold(f64::INFINITY, f64::min);
            let length = sweep_length.unwrap_or((reach - u_min).max(0.0) + size);
            sweep(&placed, &direction, length).map_err(|source| JawError::Sweep {
                jaw: jaw.index(),
                object: k,
                source,
            })
        })
        .collect()
}

pub use crate::geometry::polygon::{boundary_distance, segment_distance};

/// The distance from `p` to a region's boundary (outer loop and holes).
pub(crate) fn region_boundary_distance(p: &Point2<f64>, region: &Region) -> f64 {
    region
        .loops()
        .map(|l| boundary_distance(l, p))
        .fold(f64::INFINITY, f64::min)
}

/// The area `polygon` shares with the union of `clip`: `|P| - |P \ clip|`.
pub(crate) fn overlap_area(polygon: &[Region], clip: &[Region]) -> f64 {
    if clip.is_empty() {
        return 0.0;
    }
    let whole = boolean::total_area(polygon);
    (whole - boolean::total_area(&boolean::difference(polygon, clip))).max(0.0)
}

/// A composite of one polygon at the identity pose, for exact signed distances to it.
fn single(polygon: &Polygon) -> Composite {
    Composite::new(vec![Member {
        polygon: Arc::new(polygon.clone()),
        pose: Pose::identity(),
        owner: 0,
    }])
}

/// Checks `polygon` (jaw `jaw`'s frame) as that jaw against every grasp: each contact of the
/// jaw lies within `tolerance` of its boundary, and no object, at its grasp or swept along the
/// closing motion (`sweep_length` as in [`swept_objects`]), shares more than `tolerance * size` area with it or reaches deeper than
/// `tolerance` into it (vertex depths both ways).
///
/// # Errors
/// As [`swept_objects`]; [`JawError::GraspCount`] etc. from [`validate_grasps`].
pub fn check_jaw(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaw: Jaw,
    polygon: &Polygon,
    tolerance: f64,
    sweep_length: Option<f64>,
) -> Result<JawCheck, JawError> {
    validate_grasps(problem, grasps)?;
    let s = jaw.closing_sign();
    let size = object_size(problem);
    let contacts = jaw_contacts(problem, grasps, jaw);
    let reach = polygon
        .vertices()
        .iter()
        .chain(contacts.iter().map(|c| &c.p_e))
        .map(|v| s * v.x)
        .fold(f64::NEG_INFINITY, f64::max);
    let sweeps = swept_objects(problem, grasps, jaw, reach, sweep_length)?;
    let jaw_region = boolean::union(&[polygon.vertices().to_vec()]);

    let touches: Vec<ContactTouch> = contacts
        .iter()
        .map(|c| {
            let gap = boundary_distance(polygon.vertices(), &c.p_e);
            ContactTouch {
                object: c.object,
                contact: c.contact,
                point: [c.p_e.x, c.p_e.y],
                gap,
                touches: gap <= tolerance,
            }
        })
        .collect();
    let max_contact_gap = touches.iter().map(|t| t.gap).fold(0.0, f64::max);

    let mut max_object_overlap = 0.0_f64;
    let mut max_sweep_overlap = 0.0_f64;
    for (k, swept) in sweeps.iter().enumerate() {
        let placed = object_in_jaw(problem, grasps, jaw, k)?;
        let at_rest = boolean::union(&[placed.vertices().to_vec()]);
        max_object_overlap = max_object_overlap.max(overlap_area(&jaw_region, &at_rest));
        let moving = boolean::union(&[swept.vertices().to_vec()]);
        max_sweep_overlap = max_sweep_overlap.max(overlap_area(&jaw_region, &moving));
    }

    // Vertex depths both ways catch deep thin spikes an area test could miss.
    let all_sweeps = Composite::new(
        sweeps
            .iter()
            .enumerate()
            .map(|(k, p)| Member {
                polygon: Arc::new(p.clone()),
                pose: Pose::identity(),
                owner: k,
            })
            .collect(),
    );
    let jaw_sdf = single(polygon);
    let mut max_penetration_depth = 0.0_f64;
    for v in polygon.vertices() {
        max_penetration_depth =
            max_penetration_depth.max(-all_sweeps.signed_distance(v, None).distance);
    }
    for swept in &sweeps {
        for v in swept.vertices() {
            max_penetration_depth =
                max_penetration_depth.max(-jaw_sdf.signed_distance(v, None).distance);
        }
    }

    let area_tolerance = tolerance * size;
    let passed = max_contact_gap <= tolerance
        && max_object_overlap <= area_tolerance
        && max_sweep_overlap <= area_tolerance
        && max_penetration_depth <= tolerance;
    Ok(JawCheck {
        jaw: jaw.index(),
        contacts: touches,
        max_contact_gap,
        max_object_overlap,
        max_sweep_overlap,
        max_penetration_depth,
        tolerance,
        area_tolerance,
        size,
        passed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(x: f64, y: f64, s: f64) -> Vec<Point2<f64>> {
        vec![
            Point2::new(x, y),
            Point2::new(x + s, y),
            Point2::new(x + s, y + s),
            Point2::new(x, y + s),
        ]
    }

    #[test]
    fn segment_and_boundary_distances() {
        let a = Point2::new(0.0, 0.0);
        let b = Point2::new(2.0, 0.0);
        assert_eq!(segment_distance(&Point2::new(1.0, 1.0), &a, &b), 1.0);
        assert_eq!(segment_distance(&Point2::new(3.0, 0.0), &a, &b), 1.0);
        assert_eq!(segment_distance(&Point2::new(-1.0, 0.0), &a, &a), 1.0);
        let sq = square(0.0, 0.0, 2.0);
        assert!((boundary_distance(&sq, &Point2::new(0.5, 1.0)) - 0.5).abs() < 1e-15);
        assert!((boundary_distance(&sq, &Point2::new(3.0, 3.0)) - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn overlap_areas() {
        let a = boolean::union(&[square(0.0, 0.0, 2.0)]);
        let b = boolean::union(&[square(1.0, 1.0, 2.0)]);
        let c = boolean::union(&[square(5.0, 5.0, 1.0)]);
        assert!((overlap_area(&a, &b) - 1.0).abs() < 1e-9);
        assert!(overlap_area(&a, &c).abs() < 1e-12);
        assert_eq!(overlap_area(&a, &[]), 0.0);
    }
}
