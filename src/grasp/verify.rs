//! Independent verification of a grasp design solution (backs `effopt verify` for
//! `kind = "grasp"`): everything is recomputed from plain data, the problem and one gripper
//! configuration per object, without any of the NLP's code.
//!
//! Families (each reports its worst raw value, its violation, and whether it passed):
//! - `contact_clearance`, Eq. (3.3): in each jaw frame the composite of all objects swept along
//!   the closing direction (sweeps as in [`crate::grasp::jaws::check`]), and the exact signed
//!   distance of each of that jaw's contact points to it; `worst` is the smallest signed
//!   distance, the violation its negative part. A contact lies on its own object's boundary,
//!   so `worst` is about 0 for a good solution and negative when a contact lies inside some
//!   object's sweep.
//! - `edge_positions`: every `t` in `[f, 1 - f]`, `f` the problem's edge margin
//!   ([`GraspProblem::margin`], 0 unless the file sets `[robustness] margin`); the violation
//!   is the largest excess.
//! - `grasp_feasibility`: Problem (3.1) re-solved with [`GraspQp`] per object at its
//!   orientation relative to the object `theta_E - theta_O`, the problem's preload and wrench;
//!   the violation is the number of objects whose QP has no solution. It counts toward the
//!   overall result unless the problem is torque-robust (whose cost does not use (3.1)).
//! - `torque_robustness` (only when the problem asks for it, Sec. 3.5.2): Problem (3.5), free
//!   preload, at `w = [0, 0, +1]` and `[0, 0, -1]`; the violation is the number of objects
//!   with an infeasible QP at either.
//! - With jaw polygons: `jaw_contacts` (largest gap between a contact point and its jaw's
//!   boundary) and `jaw_penetration` (largest penetration depth, or overlap area divided by
//!   the objects' size, of any object at its grasp or swept while closing), from
//!   [`check_jaw`]; and, for information only, `jaw_interpenetration` (Sec. 3.5.3): the
//!   largest area jaw 1, swept along its closing motion onto object `k` (it sits at
//!   `(gamma[k], 0)` in jaw 0's frame when closed), shares with jaw 0, as a length (area over
//!   size). It does not count toward the result, as the basic formulation (Problem 3.4) does
//!   not exclude it (Fig. 3-19).
//!
//! Tolerances: `tolerance` is a length; areas are compared with `tolerance` times the
//! objects' size ([`object_size`]).

use std::sync::Arc;

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use crate::geometry::boolean;
use crate::geometry::composite::{Composite, Member};
use crate::geometry::sweep::sweep;
use crate::geometry::{Polygon, Pose};
use crate::grasp::config::ObjectGrasp;
use crate::grasp::jaws::check::overlap_area;
use crate::grasp::jaws::{
    check_jaw, jaw_contacts, object_size, swept_objects, validate_grasps, JawCheck,
};
use crate::grasp::problem::{GraspProblem, Jaw};
use crate::grasp::qp::{GraspQp, Preload, QpSettings};

/// The result of one family of checks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FamilyCheck {
    /// The family's worst raw value (its meaning is per family, see the module docs).
    pub worst: f64,
    /// How far the worst value is beyond what is allowed (0 when within).
    pub violation: f64,
    /// Whether the family passed.
    pub passed: bool,
    /// Whether the family counts toward [`GraspVerification::passed`].
    pub counted: bool,
    /// Where the worst value occurs (a short description), when anywhere.
    pub at: Option<String>,
}

impl FamilyCheck {
    fn new(worst: f64, violation: f64, tolerance: f64, at: Option<String>) -> Self {
        Self {
            worst,
            violation,
            passed: violation <= tolerance,
            counted: true,
            at,
        }
    }

    /// For counts: passed only when the count is zero.
    fn count(n: usize, at: Option<String>) -> Self {
        Self {
            worst: n as f64,
            violation: n as f64,
            passed: n == 0,
            counted: true,
            at,
        }
    }
}

/// Per-object results.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectVerification {
    /// The metric the problem's cost uses: Problem (3.1)'s `J_G*`, or for torque-robust
    /// problems the sum of Problem (3.5)'s at `+1` and `-1` torque; `None` where infeasible.
    pub quality: Option<f64>,
    /// Problem (3.1)'s `J_G*` at the problem's preload and wrench; `None` where infeasible.
    pub preloaded_quality: Option<f64>,
    /// Problem (3.5)'s `J_G*` at `w = [0,0,+1]` and `[0,0,-1]` (torque-robust problems only).
    pub torque_qualities: Option<[Option<f64>; 2]>,
    /// The smallest signed distance of this object's contacts to its jaw's swept composite.
    pub min_clearance: f64,
    /// Why a QP could not be set up or solved, when it could not.
    pub failure: Option<String>,
}

/// The verification of a grasp solution.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraspVerification {
    /// True when there are no errors and every counted family passed.
    pub passed: bool,
    /// The largest violation over the counted families (counts for the QP families).
    pub max_violation: f64,
    /// The length tolerance used.
    pub tolerance: f64,
    /// Inputs that could not be checked (wrong counts, invalid jaw polygons); any fails.
    pub errors: Vec<String>,
    /// Eq. (3.3) for every contact.
    pub contact_clearance: Option<FamilyCheck>,
    /// `t` within `[f, 1 - f]` (`f` the problem's edge margin).
    pub edge_positions: Option<FamilyCheck>,
    /// Problem (3.1) feasible per object.
    pub grasp_feasibility: Option<FamilyCheck>,
    /// Problem (3.5) feasible at both torques (torque-robust problems only).
    pub torque_robustness: Option<FamilyCheck>,
    /// Jaw polygons touch their contacts (when jaws are given).
    pub jaw_contacts: Option<FamilyCheck>,
    /// Jaw polygons penetrate no object, at rest or while closing (when jaws are given).
    pub jaw_penetration: Option<FamilyCheck>,
    /// Jaw-jaw overlap while closing (information only, Sec. 3.5.3).
    pub jaw_interpenetration: Option<FamilyCheck>,
    /// Per object.
    pub objects: Vec<ObjectVerification>,
    /// The detailed jaw checks (when jaws are given and valid).
    pub jaw_checks: Vec<JawCheck>,
}

/// Settings of [`verify_grasp_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifySettings {
    /// Length tolerance (areas: times the objects' size). Default `1e-6`.
    pub tolerance: f64,
    /// Sweep length of Eq. (3.3) and of the jaw checks. Default `None`: long enough to reach
    /// past every contact and jaw vertex (most conservative; see [`crate::grasp::jaws::check`]).
    /// `Some(L_s)` checks exactly what an NLP with sweep length `L_s` enforced.
    pub sweep_length: Option<f64>,
}

impl Default for VerifySettings {
    fn default() -> Self {
        Self {
            tolerance: 1e-6,
            sweep_length: None,
        }
    }
}

/// Verifies `grasps` (one per object) for `problem`, and the jaw polygons (each in its own jaw
/// frame, as in `solution.json`) when given, to the length `tolerance`, with the conservative
/// default sweep length ([`VerifySettings`]).
pub fn verify_grasp(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaws: Option<&[Vec<[f64; 2]>; 2]>,
    tolerance: f64,
) -> GraspVerification {
    verify_grasp_with(
        problem,
        grasps,
        jaws,
        &VerifySettings {
            tolerance,
            sweep_length: None,
        },
    )
}

/// [`verify_grasp`] with explicit settings.
pub fn verify_grasp_with(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaws: Option<&[Vec<[f64; 2]>; 2]>,
    settings: &VerifySettings,
) -> GraspVerification {
    let tolerance = settings.tolerance;
    let sweep_length = settings.sweep_length;
    let mut v = GraspVerification {
        passed: false,
        max_violation: 0.0,
        tolerance,
        errors: Vec::new(),
        contact_clearance: None,
        edge_positions: None,
        grasp_feasibility: None,
        torque_robustness: None,
        jaw_contacts: None,
        jaw_penetration: None,
        jaw_interpenetration: None,
        objects: Vec::new(),
        jaw_checks: Vec::new(),
    };
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        v.errors.push(format!(
            "tolerance must be finite and >= 0, got {tolerance}"
        ));
        return v;
    }
    if sweep_length.is_some_and(|l| !(l.is_finite() && l >= 0.0)) {
        v.errors.push(format!(
            "sweep length must be finite and >= 0, got {sweep_length:?}"
        ));
        return v;
    }
    if let Err(e) = validate_grasps(problem, grasps) {
        v.errors.push(e.to_string());
        return v;
    }

    v.edge_positions = Some(edge_positions(problem, grasps, tolerance));
    let clearances = match contact_clearance(problem, grasps, sweep_length) {
        Ok(c) => c,
        Err(e) => {
            v.errors.push(e);
            return v;
        }
    };
    let (worst_c, at_c) = clearances
        .iter()
        .enumerate()
        .flat_map(|(k, c)| c.iter().map(move |(i, d)| (k, *i, *d)))
        .fold((f64::INFINITY, None), |(w, at), (k, i, d)| {
            if d < w {
                (d, Some(format!("object {k} contact {i}")))
            } else {
                (w, at)
            }
        });
    v.contact_clearance = Some(FamilyCheck::new(
        worst_c,
        (-worst_c).max(0.0),
        tolerance,
        at_c,
    ));

    qp_families(problem, grasps, &clearances, &mut v);
    if let Some(jaws) = jaws {
        jaw_families(problem, grasps, jaws, settings, &mut v);
    }

    let counted: Vec<&FamilyCheck> = [
        &v.contact_clearance,
        &v.edge_positions,
        &v.grasp_feasibility,
        &v.torque_robustness,
        &v.jaw_contacts,
        &v.jaw_penetration,
        &v.jaw_interpenetration,
    ]
    .into_iter()
    .flatten()
    .filter(|f| f.counted)
    .collect();
    v.max_violation = counted.iter().map(|f| f.violation).fold(0.0, f64::max);
    v.passed = v.errors.is_empty() && counted.iter().all(|f| f.passed);
    v
}

fn edge_positions(problem: &GraspProblem, grasps: &[ObjectGrasp], tolerance: f64) -> FamilyCheck {
    let (lo, hi) = problem.t_bounds();
    let mut worst = 0.0_f64;
    let mut at = None;
    for (k, g) in grasps.iter().enumerate() {
        for (i, &t) in g.t.iter().enumerate() {
            let excess = (lo - t).max(t - hi).max(0.0);
            if excess > worst {
                worst = excess;
                at = Some(format!("object {k} contact {i}: t = {t}"));
            }
        }
    }
    FamilyCheck::new(worst, worst, tolerance, at)
}

/// Per object, `(contact i, signed distance of p_i^{E_j}[k] to jaw j's swept composite)`.
fn contact_clearance(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    sweep_length: Option<f64>,
) -> Result<Vec<Vec<(usize, f64)>>, String> {
    let mut out = vec![Vec::new(); problem.objects.len()];
    for jaw in [Jaw::Zero, Jaw::One] {
        let s = jaw.closing_sign();
        let contacts = jaw_contacts(problem, grasps, jaw);
        if contacts.is_empty() {
            continue;
        }
        let reach = contacts
            .iter()
            .map(|c| s * c.p_e.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let sweeps =
            swept_objects(problem, grasps, jaw, reach, sweep_length).map_err(|e| e.to_string())?;
        let composite = Composite::new(
            sweeps
                .into_iter()
                .enumerate()
                .map(|(k, p)| Member {
                    polygon: Arc::new(p),
                    pose: Pose::identity(),
                    owner: k,
                })
                .collect(),
        );
        for c in &contacts {
            // Eq. (3.3): phi~_j, the SDF of the union over all k of the swept objects.
            let d = composite.signed_distance(&c.p_e, None).distance;
            out[c.object].push((c.contact, d));
        }
    }
    for o in &mut out {
        o.sort_by_key(|(i, _)| *i);
    }
    Ok(out)
}

fn qp_families(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    clearances: &[Vec<(usize, f64)>],
    v: &mut GraspVerification,
) {
    let settings = QpSettings::default();
    let mut infeasible = Vec::new();
    let mut torque_infeasible = Vec::new();
    for (k, (o, g)) in problem.objects.iter().zip(grasps).enumerate() {
        let theta = g.effector.theta - o.pose.theta;
        let mut failure = None;
        let mut solve = |preload: Preload, wrench: [f64; 3]| -> Option<f64> {
            let result = GraspQp::new(&o.object, problem.friction, preload, wrench, &settings)
                .and_then(|mut qp| qp.grasp_metric(theta, &g.t));
            match result {
                Ok(m) => Some(m),
                Err(e) => {
                    failure.get_or_insert_with(|| e.to_string());
                    None
                }
            }
        };
        let preloaded = solve(Preload::Fixed(problem.preload), problem.wrench);
        let torque = problem.torque_robust.then(|| {
            [
                solve(Preload::Free, [0.0, 0.0, 1.0]),
                solve(Preload::Free, [0.0, 0.0, -1.0]),
            ]
        });
        if preloaded.is_none() {
            infeasible.push(k);
        }
        let quality = match torque {
            Some([Some(a), Some(b)]) => Some(a + b),
            Some(_) => {
                torque_infeasible.push(k);
                None
            }
            None => preloaded,
        };
        v.objects.push(ObjectVerification {
            quality,
            preloaded_quality: preloaded,
            torque_qualities: torque,
            min_clearance: clearances[k]
                .iter()
                .map(|(_, d)| *d)
                .fold(f64::INFINITY, f64::min),
            failure,
        });
    }
    let list = |ks: &[usize]| (!ks.is_empty()).then(|| format!("infeasible objects {ks:?}"));
    let mut feasibility = FamilyCheck::count(infeasible.len(), list(&infeasible));
    feasibility.counted = !problem.torque_robust;
    v.grasp_feasibility = Some(feasibility);
    if problem.torque_robust {
        v.torque_robustness = Some(FamilyCheck::count(
            torque_infeasible.len(),
            list(&torque_infeasible),
        ));
    }
}

fn jaw_families(
    problem: &GraspProblem,
    grasps: &[ObjectGrasp],
    jaws: &[Vec<[f64; 2]>; 2],
    settings: &VerifySettings,
    v: &mut GraspVerification,
) {
    let tolerance = settings.tolerance;
    let mut polygons = Vec::with_capacity(2);
    for (j, verts) in jaws.iter().enumerate() {
        match Polygon::new(verts.iter().map(|p| Point2::new(p[0], p[1])).collect()) {
            Ok(p) => polygons.push(p),
            Err(e) => v.errors.push(format!("jaw {j}: {e}")),
        }
    }
    if polygons.len() != 2 {
        return;
    }
    let size = object_size(problem);
    let mut gap = (0.0_f64, None);
    let mut pen = (0.0_f64, None);
    for (jaw, polygon) in [Jaw::Zero, Jaw::One].into_iter().zip(&polygons) {
        let check = match check_jaw(
            problem,
            grasps,
            jaw,
            polygon,
            tolerance,
            settings.sweep_length,
        ) {
            Ok(c) => c,
            Err(e) => {
                v.errors.push(format!("jaw {}: {e}", jaw.index()));
                continue;
            }
        };
        for c in &check.contacts {
            if c.gap > gap.0 {
                gap = (
                    c.gap,
                    Some(format!(
                        "jaw {}: object {} contact {}",
                        check.jaw, c.object, c.contact
                    )),
                );
            }
        }
        let depth = check
            .max_penetration_depth
            .max(check.max_object_overlap.max(check.max_sweep_overlap) / size);
        if depth > pen.0 {
            pen = (depth, Some(format!("jaw {}", check.jaw)));
        }
        v.jaw_checks.push(check);
    }
    v.jaw_contacts = Some(FamilyCheck::new(gap.0, gap.0, tolerance, gap.1));
    v.jaw_penetration = Some(FamilyCheck::new(pen.0, pen.0, tolerance, pen.1));
    let mut inter = interpenetration(grasps, &polygons, size);
    inter.passed = inter.violation <= tolerance;
    inter.counted = false;
    v.jaw_interpenetration = Some(inter);
}

/// Sec. 3.5.3: per grasp `k`, jaw 1 placed in jaw 0's frame at `(gamma[k], 0)` and swept along
/// `+x` (where it was before closing) by far more than the jaws' extent, against jaw 0.
fn interpenetration(grasps: &[ObjectGrasp], jaws: &[Polygon], size: f64) -> FamilyCheck {
    let (lo0, hi0) = jaws[0].bounds();
    let (lo1, hi1) = jaws[1].bounds();
    let extent = (hi0 - lo0).norm() + (hi1 - lo1).norm() + size;
    let jaw0 = boolean::union(&[jaws[0].vertices().to_vec()]);
    let mut worst = (0.0_f64, None);
    for (k, g) in grasps.iter().enumerate() {
        let placed: Vec<Point2<f64>> = jaws[1]
            .vertices()
            .iter()
            .map(|p| Point2::new(p.x + g.opening, p.y))
            .collect();
        let Ok(placed) = Polygon::new(placed) else {
            continue;
        };
        let Ok(swept) = sweep(&placed, &Vector2::x(), extent) else {
            continue;
        };
        let area = overlap_area(&jaw0, &boolean::union(&[swept.vertices().to_vec()]));
        if area / size > worst.0 {
            worst = (area / size, Some(format!("closing on object {k}")));
        }
    }
    FamilyCheck::new(worst.0, worst.0, 0.0, worst.1)
}
