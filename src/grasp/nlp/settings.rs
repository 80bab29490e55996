//! Settings, errors and evaluation statistics of the gripper design NLP.

use super::keepout::KeepoutSettings;
use crate::grasp::qp::{QpError, QpSettings};

/// Settings of the gripper design NLP.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspSettings {
    /// The grasp QP solver's settings. Default: [`QpSettings::default`].
    pub qp: QpSettings,
    /// Sweep length `L_s` of Eq. (3.3) in the jaw frames, in the NLP's length unit (the
    /// multi-start runs in internal units, [`crate::grasp::scale`]). Default `None`:
    /// `sweep_factor` times the largest object diameter.
    pub sweep_length: Option<f64>,
    /// Default `3.0`: the swept object must reach past the fully open jaw; the opening is at
    /// most about one object diameter when the gripper closes on an object, plus the object's
    /// own extent, plus a margin of one diameter.
    pub sweep_factor: f64,
    /// Fix the gauge freedoms (module docs): `Some(true)` always, `Some(false)` never.
    /// Default `None`: only when there is no `J_P` term (then they are true symmetries).
    pub fix_gauge: Option<bool>,
    /// A grasp metric above this many times the largest object metric at the run's start
    /// counts as a failed evaluation (Ipopt backtracks), Sec. 3.4: `J_G*` grows without bound
    /// towards infeasible grasps and its gradient with it, which ruins the quasi-Newton model.
    /// Relative to the start, so that no unit enters. Default `1e3`.
    pub metric_cap: f64,
    /// Jaw-jaw interpenetration keep-outs (Sec. 3.5.3, [`super::keepout`]). Default `None` (off, as
    /// in the thesis's main examples).
    pub jaw_keepout: Option<KeepoutSettings>,
    /// Offset behind each contact, in units of the largest object diameter, at which the
    /// own-object occlusion row measures (see [`super::nonpen`]). Default `1e-3`.
    pub occlusion_offset: f64,
    /// Ipopt's iteration limit per run. Default `500` (the SDF ridges and the QP's active-set
    /// changes make the problem non-smooth: runs rarely meet `tol` and mostly stop here, at
    /// feasible points whose cost no longer improves much).
    pub max_iterations: usize,
    /// Ipopt's `tol`. Default `1e-6`.
    pub tolerance: f64,
    /// Largest constraint violation (`max(0, -phi)`) for a run's point to pass the exact check
    /// (in the NLP's length unit: internal units in the multi-start). Default `1e-6`.
    pub constraint_tolerance: f64,
    /// One non-penetration row per contact and *other* object (`phi_j^{(k, m)}`, the signed
    /// distance to object `m`'s sweep alone, [`super::nonpen::SweptScene::member_distance`])
    /// instead of one per contact to the union of the other objects' sweeps. Both say the same
    /// (outside the union is outside every member); the union's row switches between members
    /// where several sweeps are near a contact, which is where compact designs end. Ignored
    /// (the union rows) with jaw keep-outs or a single object. With it on, a multi-start run
    /// turns Ipopt's acceptable-level exit off ([`crate::grasp::multistart::solver_options`]).
    /// Default `false` (measured in docs/auto-contacts.md: on the torque-robust example the
    /// runs converge and the best design is `solved`; on the compact and non-convex ones,
    /// whose runs stop at kinks of the grasp metric, the best designs stay `feasible`, dearer
    /// and slower).
    pub member_rows: bool,
    /// A multi-start run that ends at a feasible point without meeting Ipopt's tolerance is
    /// solved once more from that point with the grasp QPs' active sets held and the rows per
    /// other object ([`crate::grasp::multistart`]'s `polish`); its answer replaces the run's
    /// point only when it is a converged point of Problem (3.4) itself (`solved`). Default
    /// `false` (measured in docs/auto-contacts.md, 2026-12-17: on the torque-robust auto
    /// example 7 of 20 runs end `solved` with it, the best of them 9% dearer than the best
    /// `feasible` design, at several times the CPU time; on the compact one 2 of 195).
    pub hold_active_set: bool,
    /// With [`GraspSettings::hold_active_set`], a held re-solve whose answer has an infeasible
    /// grasp QP is repeated with the conditions under which the held system is the QP's own
    /// solution as rows `>= 0` (the held friction-cone rows' multipliers, the left-out rows'
    /// slacks; `crate::grasp::nlp`'s `validity`), so that Ipopt cannot leave the region where
    /// the held metric is `J_G*`. Default `true` (measured in docs/auto-contacts.md).
    pub held_validity: bool,
}

impl Default for GraspSettings {
    fn default() -> Self {
        Self {
            qp: QpSettings::default(),
            sweep_length: None,
            sweep_factor: 3.0,
            fix_gauge: None,
            metric_cap: 1e3,
            jaw_keepout: None,
            occlusion_offset: 1e-3,
            max_iterations: 500,
            tolerance: 1e-6,
            constraint_tolerance: 1e-6,
            member_rows: false,
            hold_active_set: false,
            held_validity: true,
        }
    }
}

/// Errors while setting up the NLP.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GraspNlpError {
    /// A grasp QP workspace could not be built.
    #[error("object {object}: {source}")]
    Qp {
        /// The object index.
        object: usize,
        /// The QP error.
        source: QpError,
    },
    /// The problem has no objects.
    #[error("the problem has no objects")]
    NoObjects,
    /// The starting point has the wrong length.
    #[error("starting point has {got} entries, expected {expected}")]
    StartLength {
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
}

/// Time spent in the evaluations (for the QP's share of the run time).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct EvalStats {
    /// Seconds in the grasp QPs.
    pub qp_seconds: f64,
    /// Seconds in the swept shapes and signed distances.
    pub geometry_seconds: f64,
    /// Number of cost evaluations (each solves every QP once, or stops at the first that
    /// fails).
    pub cost_evaluations: usize,
    /// Number of cost evaluations that failed (an infeasible QP or a metric above the cap).
    pub failed_cost_evaluations: usize,
    /// Number of grasp QPs solved by the NLP's workspaces (repeated solves at the same
    /// parameters, served from the workspace's last solution, not counted).
    pub qp_solves: usize,
    /// Number of constraint evaluations.
    pub constraint_evaluations: usize,
}
