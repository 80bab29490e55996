//! The solution of a contact-trajectory problem, serialized exactly as the file contract's
//! `solution.json` (`kind = "contact"`).

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

use crate::contact::kinematics::Kinematics;
use crate::contact::layout::State;
use crate::geometry::Pose;
use crate::io::point_serde;
use crate::nlp::linear_solver::LinearSolver;
use crate::nlp::{classify, Residuals, Status, StopRule, Termination};

/// The `kind` tag of a contact solution: always `"contact"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ContactKind {
    /// `"contact"`.
    #[default]
    #[serde(rename = "contact")]
    Contact,
}

/// The parameterization (Sec. 2.4) a solve used: `"full"` or `"reduced"` in `solution.json`
/// (an `auto` request resolves to one of them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UsedParameterization {
    /// Poses and path lengths are all variables.
    Full,
    /// Free variables per step, the rest solved from continuity.
    Reduced,
}

/// A solved (or attempted) contact-trajectory problem, field for field the contract's
/// `solution.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSolution {
    /// Always `"contact"`.
    pub kind: ContactKind,
    /// How the solve ended ([`crate::nlp::classify`]): `solved` only when Ipopt met its
    /// tolerance *and* `max_violation` is within the problem's tolerance; `feasible` when the
    /// latter holds and the solve ended by another rule.
    pub status: Status,
    /// Ipopt's status and the stopping rule that ended the solve (a file without it reads as
    /// "not run": `verify` recomputes the rest and does not depend on it).
    #[serde(default = "Termination::not_run")]
    pub termination: Termination,
    /// The NLP's KKT residuals at the written point (a file without them reads as unknown).
    #[serde(default)]
    pub residuals: Residuals,
    /// The parameterization the solve used (a file without it, written before the field
    /// existed, reads as `None`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameterization: Option<UsedParameterization>,
    /// Why the written point is not usable (any status but `solved` and `feasible`), in words.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The cost `J` at the written point; NaN (`null` in the file) when a cost term reads
    /// `phi` and the point's exact check was not done (see `max_violation`).
    #[serde(with = "point_serde::unknown_as_null")]
    pub objective: f64,
    /// Ipopt iterations.
    pub iterations: usize,
    /// The linear solver Ipopt factorized with in the solve that produced the written point
    /// (absent in files written before the field existed, and when no solve ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_solver: Option<LinearSolver>,
    /// Wall time of the whole solve (setup and Ipopt), seconds.
    pub seconds: f64,
    /// The largest of the continuity residual norm, `-phi` (non-penetration and obstacles) and
    /// the rate-limit excess, over all contacts and steps (0 when all hold). NaN (`null` in
    /// the file) when a stop cut the written point's exact check short (status `interrupted`
    /// or `time_limit`, never `solved` or `feasible`): not known; `effopt verify` computes it.
    #[serde(with = "point_serde::unknown_as_null")]
    pub max_violation: f64,
    /// The effector poses `[x, y, theta]`, `k = 0..=N_t`, world frame.
    pub effector: Vec<Pose>,
    /// Per contact, `s_i[k]` for `k = 1..=N_t`.
    pub path_length: Vec<Vec<f64>>,
    /// Per contact, the contact point in the effector frame `p_i^E[k]`, `k = 0..=N_t`: the
    /// discretized effector contact surfaces.
    #[serde(with = "point_serde::polylines")]
    pub surfaces: Vec<Vec<Point2<f64>>>,
}

impl ContactSolution {
    /// The solution's motion data from a state (status and figures filled in by the caller).
    pub(crate) fn from_state(kin: &Kinematics, state: &State) -> Self {
        let n_t = state.num_intervals();
        let n_c = state.num_contacts();
        Self {
            kind: ContactKind::Contact,
            status: Status::Failed,
            termination: Termination::not_run(),
            residuals: Residuals::unknown("no solve ran"),
            parameterization: None,
            reason: None,
            objective: f64::NAN,
            iterations: 0,
            linear_solver: None,
            seconds: 0.0,
            max_violation: f64::NAN,
            effector: state.poses.clone(),
            path_length: (0..n_c)
                .map(|i| (1..=n_t).map(|k| state.s(i, k)).collect())
                .collect(),
            surfaces: (0..n_c)
                .map(|i| {
                    (0..=n_t)
                        .map(|k| kin.point_e(&state.poses[k], i, k))
                        .collect()
                })
                .collect(),
        }
    }
}

impl ContactSolution {
    /// Whether the written point's exact check was done (`max_violation` known).
    pub fn checked(&self) -> bool {
        !self.max_violation.is_nan()
    }

    /// Sets `termination`, `status` and `reason` from the rule that ended the solve and the
    /// exact check of the written point (`max_violation` within `tolerance`): the library's one
    /// termination model ([`crate::nlp::classify`]). `best_feasible` says the written point is
    /// not Ipopt's last iterate but the best feasible point evaluated (the start, a round's end
    /// or an iterate whose rows held), which is never `solved`.
    pub(crate) fn conclude(
        &mut self,
        termination: Termination,
        tolerance: f64,
        best_feasible: bool,
    ) {
        let passes = self.max_violation.is_finite() && self.max_violation <= tolerance;
        let mut status = classify(termination.rule, passes);
        if best_feasible && status == Status::Solved {
            status = Status::Feasible;
        }
        self.status = status;
        self.reason = (!status.is_usable()).then(|| {
            let point = if best_feasible {
                "the best feasible point evaluated is written, not Ipopt's last iterate".to_owned()
            } else if self.max_violation.is_nan() {
                "the written point is not checked: the stop cut its exact check short, so \
                 max_violation is not known (`effopt verify` computes it)"
                    .to_owned()
            } else if passes {
                "the written point passes the exact check".to_owned()
            } else {
                format!(
                    "max_violation {:.3e} exceeds the tolerance {tolerance:.1e}",
                    self.max_violation
                )
            };
            format!("{status}: {}; {point}", termination.in_words())
        });
        self.termination = termination;
    }

    /// The solve was stopped by a time limit (an observer's, reported by Ipopt as a stop on
    /// request): the rule becomes `time_limit`, and the status `feasible` or `time_limit` by
    /// the exact check.
    pub fn time_limited(&mut self, tolerance: f64) {
        let termination = Termination {
            rule: StopRule::TimeLimit,
            ..self.termination.clone()
        };
        self.conclude(termination, tolerance, false);
    }
}
