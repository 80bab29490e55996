//! Evaluating a [`GraspQualityProblem`] (`kind = "grasp-quality"`, thesis Sec. 3.2): per object
//! the grasp QP, Problem (3.1), or Problem (3.5) when the preload is free, and its metric (3.2).
//!
//! The output serializes exactly as the file contract says:
//! `{"objects": [{"quality": 2.0, "normal_forces": [...], "tangent_forces": [...]}]}`.
//! `quality` is `null` where the QP has no solution (infeasible, or the solver failed, which
//! happens only at the very edge of feasibility); the force lists are then empty.

use serde::Serialize;

use super::problem::GraspQualityProblem;
use super::qp::{GraspQp, Preload, QpError, QpSettings};

/// The result of a grasp-quality evaluation, one entry per object in the problem's order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GraspQualityReport {
    /// Per object.
    pub objects: Vec<ObjectQuality>,
}

/// The grasp quality of one object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectQuality {
    /// `J_G*`, Eq. (3.2) at the QP's optimum; `None` (JSON `null`) where the QP has no solution.
    pub quality: Option<f64>,
    /// The normal contact forces `c_in` on the object, per contact (empty when `quality` is
    /// `None`).
    pub normal_forces: Vec<f64>,
    /// The tangential contact forces `c_it` on the object along `t_i` (the inward normal turned
    /// +90 degrees), per contact (empty when `quality` is `None`).
    pub tangent_forces: Vec<f64>,
    /// Why there is no solution (not serialized).
    #[serde(skip)]
    pub failure: Option<QpError>,
}

/// Evaluates every object's grasp QP at its `theta` and its contacts' `t`.
///
/// # Errors
/// Input the QP cannot be built from ([`QpError::NoContacts`], [`QpError::BadFriction`],
/// [`QpError::BadPreload`], [`QpError::BadWrench`], [`QpError::DegenerateEdge`],
/// [`QpError::ZeroLength`], [`QpError::NonFiniteParameter`], [`QpError::Setup`]). An
/// infeasible QP or a solver failure is not an error: it gives `quality: None`.
pub fn evaluate(
    problem: &GraspQualityProblem,
    settings: &QpSettings,
) -> Result<GraspQualityReport, QpError> {
    let mut objects = Vec::with_capacity(problem.objects.len());
    for k in 0..problem.objects.len() {
        let (mut qp, t) = object_qp(problem, k, settings)?;
        objects.push(match qp.solve(problem.objects[k].theta, &t) {
            Ok(s) => ObjectQuality {
                quality: Some(s.grasp_metric),
                normal_forces: s.normal_forces.clone(),
                tangent_forces: s.tangent_forces.clone(),
                failure: None,
            },
            Err(e @ (QpError::Infeasible | QpError::SolverFailed(_))) => ObjectQuality {
                quality: None,
                normal_forces: Vec::new(),
                tangent_forces: Vec::new(),
                failure: Some(e),
            },
            Err(e) => return Err(e),
        });
    }
    Ok(GraspQualityReport { objects })
}

/// Of `samples` orientations over a full turn, taken at increasing angular distance from
/// object `k`'s `theta` (both ways), the first at which its grasp QP has a solution with the
/// same contacts (`t`), preload and wrench; `None` when none has.
///
/// # Errors
/// As [`evaluate`], for input the QP cannot be built from.
pub fn nearest_feasible_theta(
    problem: &GraspQualityProblem,
    k: usize,
    samples: usize,
    settings: &QpSettings,
) -> Result<Option<f64>, QpError> {
    let (mut qp, t) = object_qp(problem, k, settings)?;
    let theta = problem.objects[k].theta;
    let step = std::f64::consts::TAU / samples as f64;
    Ok((0..=samples / 2)
        .flat_map(|i| [theta + step * i as f64, theta - step * i as f64])
        .find(|&at| qp.solve(at, &t).is_ok()))
}

/// The grasp QP of object `k` (Problem (3.1), or (3.5) when the preload is free) and its
/// contacts' `t`.
fn object_qp(
    problem: &GraspQualityProblem,
    k: usize,
    settings: &QpSettings,
) -> Result<(GraspQp, Vec<f64>), QpError> {
    let preload = if problem.free_preload {
        Preload::Free
    } else {
        Preload::Fixed(problem.preload)
    };
    let entry = &problem.objects[k];
    let qp = GraspQp::new(
        &entry.object,
        problem.friction,
        preload,
        problem.wrench,
        settings,
    )?;
    let t = entry.object.contacts.iter().map(|c| c.t).collect();
    Ok((qp, t))
}
