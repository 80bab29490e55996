//! Independent verification of a solution: every constraint family of Problem (2.3)
//! recomputed from the problem and the solution with the geometry kernel directly (fresh
//! composites, plain pose transforms), not through the NLP's constraint code.

use std::sync::Arc;

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use crate::contact::problem::{ContactProblem, CostKind};
use crate::contact::scale::ContactScale;
use crate::contact::solution::ContactSolution;
use crate::contact::ContactError;
use crate::geometry::composite::{merge_coinciding, Composite, Member};
use crate::geometry::Pose;

/// The worst violation of each family (0 when satisfied).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Verification {
    /// The largest continuity residual norm (Eq. (2.1)).
    pub continuity: f64,
    /// The largest `-phi[k](p_i^E[k])` (Eq. (2.2)).
    pub non_penetration: f64,
    /// The largest `-phi_Omega(p_i^E[k])` (Eq. (2.3d)).
    pub obstacles: f64,
    /// The largest rate-limit excess (Eq. (2.3e), (2.3f); a turn-rate excess as its arc at the
    /// characteristic length, see [`crate::contact::scale`]).
    pub rates: f64,
    /// The largest deviation of a coordinate that may not move from `start` (and of `E[0]`
    /// from `start` when the start is fixed); an angle as its arc at the characteristic length.
    pub fixed_dofs: f64,
    /// The largest distance between a reported surface point and `p_i^E[k]` recomputed from
    /// the reported effector poses.
    pub surfaces: f64,
    /// The cost `J` of Sec. 2.5 recomputed from the problem's `[[cost]]` terms at the reported
    /// poses and path lengths (the signed distances with fresh composites).
    pub objective: f64,
}

impl Verification {
    /// The contract's `max_violation`: the largest of continuity, non-penetration, obstacles
    /// and rates.
    pub fn max_violation(&self) -> f64 {
        self.continuity
            .max(self.non_penetration)
            .max(self.obstacles)
            .max(self.rates)
            .max(0.0)
    }

    /// True when every family, including the consistency checks, is within `length`, an
    /// absolute length in the problem's units: not the problem's relative `tolerance`, which
    /// [`Verification::passed_for`] multiplies by the characteristic length
    /// ([`ContactScale::tolerance`]) and is the check to use for `solved` and `feasible`.
    pub fn passed_within(&self, length: f64) -> bool {
        self.largest() <= length
    }

    /// [`Verification::passed_within`] at the problem's tolerance times its characteristic length
    /// ([`ContactScale::tolerance`]): the exact check of `solved` and `feasible`.
    pub fn passed_for(&self, problem: &ContactProblem) -> bool {
        self.passed_within(ContactScale::tolerance(problem))
    }

    /// The largest value over every family, the consistency checks included (what the summary
    /// of `effopt verify` prints beside the contract's `max_violation`).
    pub fn largest(&self) -> f64 {
        self.max_violation().max(self.fixed_dofs).max(self.surfaces)
    }
}

/// Recomputes every constraint of `problem` at `solution`.
///
/// # Errors
/// [`ContactError::SolutionShape`] when the solution's lists do not have the problem's sizes.
pub fn verify(
    problem: &ContactProblem,
    solution: &ContactSolution,
) -> Result<Verification, ContactError> {
    let n_t = problem.num_intervals();
    let n_c = problem.num_contacts();
    let shape = |reason: String| Err(ContactError::SolutionShape { reason });
    if solution.effector.len() != n_t + 1 {
        return shape(format!(
            "effector has {} poses, expected {}",
            solution.effector.len(),
            n_t + 1
        ));
    }
    if solution.path_length.len() != n_c || solution.path_length.iter().any(|s| s.len() != n_t) {
        return shape(format!("path_length must be {n_c} lists of {n_t} values"));
    }
    if solution.surfaces.len() != n_c || solution.surfaces.iter().any(|s| s.len() != n_t + 1) {
        return shape(format!(
            "surfaces must be {n_c} lists of {} points",
            n_t + 1
        ));
    }
    let e: &[Pose] = &solution.effector;
    // Contact points and tangents in the effector frame, straight from the definitions.
    let p_e = |i: usize, k: usize| -> Point2<f64> {
        let step = &problem.steps[k];
        let w = step.pose.transform_point(&step.contacts[i].point_o);
        e[k].inverse_transform_point(&w)
    };
    let d_e = |i: usize, k: usize| -> Vector2<f64> {
        let step = &problem.steps[k];
        let t = step.contacts[i].tangent_o;
        e[k].inverse_transform_vector(&step.pose.transform_vector(&(t / t.norm())))
    };
    let mut v = Verification::default();
    for k in 1..=n_t {
        for i in 0..n_c {
            let s = solution.path_length[i][k - 1];
            let r = p_e(i, k) - p_e(i, k - 1) - 0.5 * s * (d_e(i, k - 1) + d_e(i, k));
            v.continuity = v.continuity.max(r.norm());
        }
    }
    let members = (0..=n_t)
        .map(|j| Member {
            polygon: problem.steps[j].object.clone(),
            pose: e[j].inverse().compose(&problem.steps[j].pose),
            owner: j,
        })
        .collect();
    // Coinciding snapshots merged (the same union; see `composite::merge_coinciding`).
    let objects = Composite::new(merge_coinciding(members));
    let mut proximity = 0.0;
    for k in 0..=n_t {
        for i in 0..n_c {
            let d = objects.signed_distance(&p_e(i, k), Some(k)).distance;
            v.non_penetration = v.non_penetration.max(-d);
            proximity -= d;
        }
    }
    // Sec. 2.5: J_d (2.5.2), J_y (2.5.3), J_s (Eq. 2.4), J_const (2.5.5), weighted and summed.
    for term in &problem.cost {
        let value = match &term.kind {
            CostKind::Proximity => proximity,
            CostKind::Motion { direction } => (1..=n_t)
                .map(|k| {
                    (e[k].translation() - e[k - 1].translation())
                        .dot(direction)
                        .powi(2)
                })
                .sum(),
            CostKind::PathLength { contacts } => (0..n_c)
                .filter(|i| contacts.as_ref().is_none_or(|c| c.contains(i)))
                .map(|i| solution.path_length[i].iter().map(|s| s * s).sum::<f64>())
                .sum(),
            CostKind::Constant => 1.0,
        };
        v.objective += term.weight * value;
    }
    if !problem.obstacles.is_empty() {
        let polys: Vec<_> = problem
            .obstacles
            .iter()
            .map(|p| Arc::new(p.clone()))
            .collect();
        let mut members = Vec::new();
        for (j, ej) in e.iter().enumerate() {
            for p in &polys {
                members.push(Member {
                    polygon: p.clone(),
                    pose: ej.inverse(),
                    owner: j,
                });
            }
        }
        let obstacles = Composite::new(merge_coinciding(members));
        for k in 0..=n_t {
            for i in 0..n_c {
                let d = obstacles.signed_distance(&p_e(i, k), None).distance;
                v.obstacles = v.obstacles.max(-d);
            }
        }
    }
    let eff = &problem.effector;
    let l = ContactScale::of(problem).length;
    for k in 1..=n_t {
        let h = problem.steps[k].h;
        if let Some(vmax) = eff.max_speed {
            let d = (e[k].translation() - e[k - 1].translation()).norm();
            v.rates = v.rates.max(d - h * vmax);
        }
        if let Some(w) = eff.max_turn_rate {
            // An angle counts as its arc at radius `l` (`crate::contact::scale`).
            v.rates = v
                .rates
                .max(((e[k].theta - e[k - 1].theta).abs() - h * w) * l);
        }
    }
    let start = eff.start.to_array();
    for (k, pose) in solution.effector.iter().enumerate() {
        let pose = pose.to_array();
        for c in 0..3 {
            if !eff.dofs.allows(c) || (k == 0 && eff.fix_start) {
                let arc = if c == 2 { l } else { 1.0 };
                v.fixed_dofs = v.fixed_dofs.max((pose[c] - start[c]).abs() * arc);
            }
        }
    }
    for i in 0..n_c {
        for k in 0..=n_t {
            v.surfaces = v.surfaces.max((solution.surfaces[i][k] - p_e(i, k)).norm());
        }
    }
    Ok(v)
}
