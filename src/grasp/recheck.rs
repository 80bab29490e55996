//! The strict check of a written gripper design (backs `effopt verify`): every number the
//! design reports is recomputed from the problem and the design's configuration, in the
//! problem's internal units ([`crate::grasp::scale`]), and compared:
//! - each object's `quality` (Problem (3.1), or (3.5) at `+-` unit torque, re-solved);
//! - `cost`: the sum of the qualities plus `cost_weight` times `J_PC` (Sec. 3.5.1) of the
//!   contact points in their jaw frames, straight from its definition;
//! - `max_violation`: the contact clearance of Eq. (3.3) ([`verify_grasp_with`]), in the file's
//!   length unit;
//! - `status`: a usable word (`solved`, `feasible`) on a design that fails a constraint
//!   family is a mismatch; so is `complete` disagreeing with the jaw polygons given.
//!
//! Values compare within `1e-6` relative (and `1e-9` absolute, both on dimensionless
//! numbers); violations within the constraint tolerance (times the characteristic length).
//! `residuals` and `termination` are the solver's own record and are not recomputed (the dual
//! residual needs Ipopt's multipliers, which the file does not hold).

use serde::Serialize;

use crate::grasp::jaws::jaw_contacts;
use crate::grasp::nlp::GraspSettings;
use crate::grasp::problem::{GraspProblem, GripperCost, Jaw};
use crate::grasp::scale::Scale;
use crate::grasp::solution::GripperSolution;
use crate::grasp::verify::{verify_grasp_with, GraspVerification, VerifySettings};
use crate::io::point_serde::arrays_from_points;

/// The relative tolerance of recomputed dimensionless values.
const RELATIVE: f64 = 1e-6;
/// Their absolute floor (dimensionless).
const ABSOLUTE: f64 = 1e-9;

/// A design whose shape does not fit the problem (wrong object or contact counts): it cannot
/// be checked at all.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct ShapeMismatch(pub String);

/// The recheck of one design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignCheck {
    /// The constraint families, in internal units (lengths in units of the characteristic
    /// length).
    pub verification: GraspVerification,
    /// The recomputed cost (internal units); `None` when a grasp QP is infeasible.
    pub cost: Option<f64>,
    /// The recomputed quality of each object.
    pub quality: Vec<Option<f64>>,
    /// The recomputed `max_violation`, in the file's length unit.
    pub max_violation: f64,
    /// The characteristic length (internal length unit in the file's units).
    pub length: f64,
    /// Every written number that disagrees with its recomputed value, in words.
    pub mismatches: Vec<String>,
}

impl DesignCheck {
    /// True when every family passed and every number matched.
    pub fn passed(&self) -> bool {
        self.verification.passed && self.mismatches.is_empty()
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= RELATIVE * a.abs().max(b.abs()) + ABSOLUTE
}

/// Rechecks `design` against `problem` with the NLP's settings `nlp` (its sweep length and
/// constraint tolerance) (module docs).
///
/// `nlp` is the [`GraspSettings`] the design was solved with: [`GraspSettings::default()`] for a
/// design of `effopt solve` (with or without `--jaw-keepout`) or of [`crate::grasp::design()`]
/// with default settings. Only `sweep_length`, `sweep_factor` and `constraint_tolerance` are
/// read.
///
/// # Errors
/// [`ShapeMismatch`] when the design has not one grasp per object or not one `t` per contact.
pub fn recheck_design(
    problem: &GraspProblem,
    design: &GripperSolution,
    nlp: &GraspSettings,
) -> Result<DesignCheck, ShapeMismatch> {
    // Objects in auto mode: the contacts the design chose.
    let problem =
        &crate::grasp::auto::resolve_recorded(problem, &design.grasps).map_err(ShapeMismatch)?;
    if design.grasps.len() != problem.objects.len() {
        return Err(ShapeMismatch(format!(
            "the design has {} grasps but the problem has {} objects",
            design.grasps.len(),
            problem.objects.len()
        )));
    }
    for (k, (g, o)) in design.grasps.iter().zip(&problem.objects).enumerate() {
        if g.t.len() != o.object.contacts.len() {
            return Err(ShapeMismatch(format!(
                "object {k}: the design has {} edge positions but the object has {} contacts",
                g.t.len(),
                o.object.contacts.len()
            )));
        }
    }
    let scale = Scale::of(problem);
    let internal = scale.to_internal(problem);
    let grasps: Vec<_> = design
        .configurations()
        .iter()
        .map(|g| scale.grasp_to_internal(g))
        .collect();
    let jaws = design
        .jaws
        .as_ref()
        .map(|[a, b]| [a, b].map(|v| arrays_from_points(&scale.vertices_to_internal(v))));
    let settings = VerifySettings {
        tolerance: nlp.constraint_tolerance,
        sweep_length: Some(
            nlp.sweep_length
                .unwrap_or(nlp.sweep_factor * crate::grasp::nlp::max_diameter(&internal)),
        ),
    };
    let verification = verify_grasp_with(&internal, &grasps, jaws.as_ref(), &settings);
    let mut mismatches = Vec::new();
    let quality: Vec<Option<f64>> = verification.objects.iter().map(|o| o.quality).collect();
    for (k, (written, recomputed)) in design.grasps.iter().zip(&quality).enumerate() {
        match (written.quality, *recomputed) {
            (Some(a), Some(b)) if close(a, b) => {}
            (None, None) => {}
            (a, b) => mismatches.push(format!(
                "object {k}: quality {} written, {} recomputed",
                show(a),
                show(b)
            )),
        }
    }
    let compact = match problem.cost {
        GripperCost::Compact => problem.cost_weight * compact_cost(&internal, &grasps),
        GripperCost::None => 0.0,
    };
    let cost = quality
        .iter()
        .try_fold(0.0, |sum, q| q.map(|q| sum + q))
        .map(|q| q + compact);
    match cost {
        Some(c) if close(c, design.cost) => {}
        c => mismatches.push(format!(
            "cost {:.9e} written, {} recomputed",
            design.cost,
            show(c)
        )),
    }
    let clearance = verification
        .contact_clearance
        .as_ref()
        .map(|f| f.violation)
        .unwrap_or(f64::INFINITY);
    let max_violation = scale.length_to_file(clearance);
    let length_tol = scale.length_to_file(nlp.constraint_tolerance);
    if !(design.max_violation.is_finite()
        && (design.max_violation - max_violation).abs() <= length_tol)
    {
        mismatches.push(format!(
            "max_violation {:.3e} written, {max_violation:.3e} recomputed (tolerance {length_tol:.1e})",
            design.max_violation
        ));
    }
    if design.status.is_usable() && !verification.passed {
        mismatches.push(format!(
            "status {} written, but the design fails the constraint check",
            design.status
        ));
    }
    if design.complete != design.jaws.is_some() {
        mismatches.push(format!(
            "complete: {} written, but the jaw polygons are {}",
            design.complete,
            if design.jaws.is_some() {
                "given"
            } else {
                "absent"
            }
        ));
    }
    Ok(DesignCheck {
        verification,
        cost,
        quality,
        max_violation,
        length: scale.length,
        mismatches,
    })
}

fn show(v: Option<f64>) -> String {
    v.map_or_else(|| "null".to_owned(), |v| format!("{v:.9e}"))
}

/// `J_PC = sum_j sum_k sum_{i in M_j[k]} |p_i^{E_j}[k] - pbar_j|^2`, `pbar_j` the sum of jaw
/// `j`'s contact points divided by the number of objects (Sec. 3.5.1, as the thesis writes it).
fn compact_cost(problem: &GraspProblem, grasps: &[crate::grasp::config::ObjectGrasp]) -> f64 {
    let objects = problem.objects.len().max(1) as f64;
    [Jaw::Zero, Jaw::One]
        .into_iter()
        .map(|jaw| {
            let points = jaw_contacts(problem, grasps, jaw);
            let centre = points
                .iter()
                .fold(nalgebra::Vector2::zeros(), |s, c| s + c.p_e.coords)
                / objects;
            points
                .iter()
                .map(|c| (c.p_e.coords - centre).norm_squared())
                .sum::<f64>()
        })
        .sum()
}
