//! Multi-start solving of Problem (3.4) (thesis Sec. 3.1.2): many NLP runs from randomized
//! starts, the best `keep` reported.
//!
//! Reproducibility: run `r` draws every random number from a ChaCha8 generator seeded with the
//! problem's `seed` and `r` only ([`run_rng`]), so a run's result does not depend on which
//! process, shard or order runs it. [`best`] orders outcomes totally by what each outcome is
//! on its own (usable and complete first, then usable without jaws, then the rest; then cost,
//! then run index) and keeps a design once when another one before it has the same
//! configuration ([`RunOutcome::same_design`]), so keeping each shard's best `keep` and
//! selecting again over the union ([`ShardOutcomes::merge`]) gives the single-machine result
//! (exactly, unless near-duplicates chain across shards).
//!
//! Every run reports its own status ([`crate::nlp::classify`]), termination and residuals,
//! and builds its own design's jaws (Sec. 3.1.2): a design whose jaws cannot be built is
//! kept as incomplete (`complete: false` in the file, with the reason) and ranks after every
//! complete one.
//!
//! Starts (Sec. 3.4: Ipopt stays QP-feasible only when it starts so). Per object, the effector
//! orientation relative to the object is built from the contacts' normals: the closing axis
//! `a` is the normalized sum of `s_j n_i` (jaw 0's inward normals should point along `+x` of
//! `E`, jaw 1's along `-x`); it is jittered randomly and accepted when every grasp QP of the
//! object is feasible, with shrinking jitter, then uniformly random orientations as fallback.
//! The contacts' `t` are the file's guesses where given, else uniform in `[0.2, 0.8]`, both
//! kept within the edge margin's `[f, 1 - f]` ([`GraspProblem::margin`]); for an object whose
//! contacts the program chose, the orientation and `t` start from the candidate screen's
//! ([`make_start_from`]). The vertical coordinates are randomized (Sec. 3.3: the vertical order of the objects in the jaw
//! frames does not change during a solve): the objects are stacked along `E`'s y axis in a
//! random order with random gaps, each centred between the jaws, the opening equal to the
//! object's width along the closing axis.
//!
//! Layout: this module holds the settings, the outcome of a run and the selection of the best
//! outcomes (shards and merge included); the `start` module builds a run's start
//! ([`make_start`], and [`orientation_diagnosis`] when it cannot); the `run` module solves one
//! run (the stall detection, the choice of the reported point, its jaws, termination and
//! status: [`run_with_terms`], [`termination`], [`point_status`]).

mod polish;
mod run;
mod start;

pub use polish::{HeldReport, HeldVerdict, HELD_ROUNDS};
pub use run::{
    point_status, run, run_assigned, run_isolated, run_with_terms, solver_options, termination,
};
pub use start::{
    cone_obstruction, make_start, make_start_from, orientation_diagnosis, run_rng, Start, StartHint,
};

use serde::{Deserialize, Serialize};

use crate::grasp::auto::AutoSettings;
use crate::grasp::jaws::JawSettings;
use crate::grasp::nlp::GraspSettings;
use crate::grasp::problem::GraspProblem;
use crate::grasp::scale::Scale;
use crate::grasp::solution::{GraspRecord, GraspSolution, GripperSolution};
use crate::io::point_serde::points_from_arrays;
use crate::nlp::linear_solver::LinearSolver;
use crate::nlp::{Residuals, Status, Termination};

/// How starts are drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct StartSettings {
    /// Largest random change of the normal-based orientation, radians. Default `0.4`.
    pub theta_jitter: f64,
    /// Attempts with (shrinking) jitter before random orientations are tried. Default `20`.
    pub jitter_attempts: usize,
    /// Uniformly random orientations tried after that. Default `200`.
    pub random_attempts: usize,
    /// Largest gap between vertically stacked objects, in units of the largest object
    /// diameter. Default `0.5`.
    pub max_gap: f64,
}

impl Default for StartSettings {
    fn default() -> Self {
        Self {
            theta_jitter: 0.4,
            jitter_attempts: 20,
            random_attempts: 200,
            max_gap: 0.5,
        }
    }
}

/// Settings of one multi-start run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MultistartSettings {
    /// The NLP's settings.
    pub nlp: GraspSettings,
    /// The start construction.
    pub start: StartSettings,
    /// The jaw construction of each run's design (its sweep length is the NLP's).
    pub jaws: JawSettings,
    /// The choice of contacts for objects in auto mode ([`crate::grasp::auto`]).
    pub auto: AutoSettings,
}

/// How the start of a run was made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartReport {
    /// Whether every object's grasp QP was feasible at the start.
    pub feasible: bool,
    /// Orientation attempts per object.
    pub attempts: Vec<usize>,
    /// Objects whose start could not be made QP-feasible.
    pub infeasible_objects: Vec<usize>,
}

/// The result of one NLP run (serializable so worker processes can ship it as JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOutcome {
    /// The run index.
    pub run: usize,
    /// The status of the reported point ([`crate::nlp::classify`]).
    pub status: Status,
    /// Ipopt's status and the stopping rule that ended the run.
    pub termination: Termination,
    /// The NLP's KKT residuals at the reported point, in internal units.
    pub residuals: Residuals,
    /// The objective (3.4a) at the result, in internal units (dimensionless); `None` when it
    /// could not be evaluated.
    pub cost: Option<f64>,
    /// Largest non-penetration violation, in the file's length unit; `None` when the swept
    /// shapes could not be formed.
    pub max_violation: Option<f64>,
    /// Per-object grasps at the result, in the file's units.
    pub grasps: Vec<GraspRecord>,
    /// The design's two jaw polygons (each in its own jaw frame, file units); `None` when they
    /// could not be built (see `jaw_error`) or the run produced no design.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaws: Option<[Vec<[f64; 2]>; 2]>,
    /// Why the jaws could not be built, when a design exists but has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jaw_error: Option<String>,
    /// Ipopt iterations.
    pub iterations: usize,
    /// The linear solver of the run's NLP solve (`None` when no solve ran).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear_solver: Option<LinearSolver>,
    /// Seconds of the whole run (start construction included).
    pub seconds: f64,
    /// Seconds inside the grasp QPs.
    pub qp_seconds: f64,
    /// Seconds in swept shapes and signed distances.
    pub geometry_seconds: f64,
    /// How the start was made.
    pub start: StartReport,
    /// Why the run's point is not usable (any status but `solved` and `feasible`), in words:
    /// no QP-feasible start (and whether any orientation could be), an NLP that could not be
    /// set up, a solver error or a panic, a dead worker process, a point that fails the exact
    /// check. `None` for a usable point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
    /// The re-solve with the grasp QPs' active sets held ([`GraspSettings::hold_active_set`]),
    /// when one ran: whether it replaced the run's point, or which test failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held: Option<HeldReport>,
}

impl RunOutcome {
    /// The outcome of run `run` of `problem` that produced nothing, failed for `why`.
    pub fn failed(problem: &GraspProblem, run: usize, why: impl Into<String>) -> Self {
        let mut o = Self::failed_without_problem(run, why);
        o.start.attempts = vec![0; problem.objects.len()];
        o
    }

    /// [`RunOutcome::failed`] with an empty start report.
    pub(crate) fn failed_without_problem(run: usize, why: impl Into<String>) -> Self {
        RunOutcome {
            run,
            status: Status::Failed,
            termination: Termination::not_run(),
            residuals: Residuals::unknown("no solve ran"),
            cost: None,
            max_violation: None,
            grasps: Vec::new(),
            jaws: None,
            jaw_error: None,
            iterations: 0,
            linear_solver: None,
            seconds: 0.0,
            qp_seconds: 0.0,
            geometry_seconds: 0.0,
            start: StartReport {
                feasible: false,
                attempts: Vec::new(),
                infeasible_objects: Vec::new(),
            },
            failure: Some(why.into()),
            held: None,
        }
    }

    /// Whether the outcome is a usable design: status `solved` or `feasible`.
    pub fn is_usable(&self) -> bool {
        self.status.is_usable() && self.cost.is_some_and(f64::is_finite)
    }

    /// Whether the outcome is a usable design with both jaws.
    pub fn is_complete(&self) -> bool {
        self.is_usable() && self.jaws.is_some()
    }

    /// The total order of [`best`]: usable with jaws, usable without, other designs with a
    /// finite cost, the rest; then cost, then run index.
    pub fn order_key(&self) -> (u8, f64, usize) {
        let class = if self.is_complete() {
            0
        } else if self.is_usable() {
            1
        } else if self.cost.is_some_and(f64::is_finite) {
            2
        } else {
            3
        };
        (class, self.cost.unwrap_or(f64::INFINITY), self.run)
    }

    /// Whether two outcomes are the same design: both have a finite cost and, object by
    /// object, the same contacts (auto mode), effector positions and openings within `1e-4` of
    /// the larger opening, angles
    /// within `1e-4` rad, edge positions within `1e-4` (scale-free: relative to the designs'
    /// own size).
    pub fn same_design(&self, other: &RunOutcome) -> bool {
        const REL: f64 = 1e-4;
        let finite = |o: &RunOutcome| o.cost.is_some_and(f64::is_finite);
        if !finite(self) || !finite(other) || self.grasps.len() != other.grasps.len() {
            return false;
        }
        let size = self
            .grasps
            .iter()
            .chain(&other.grasps)
            .map(|g| g.opening.abs())
            .fold(f64::MIN_POSITIVE, f64::max);
        self.grasps.iter().zip(&other.grasps).all(|(a, b)| {
            let turn = (a.effector.theta - b.effector.theta).rem_euclid(std::f64::consts::TAU);
            (a.effector.x - b.effector.x).abs() <= REL * size
                && (a.effector.y - b.effector.y).abs() <= REL * size
                && (a.opening - b.opening).abs() <= REL * size
                && turn.min(std::f64::consts::TAU - turn) <= REL
                && a.contacts == b.contacts
                && a.t.len() == b.t.len()
                && a.t.iter().zip(&b.t).all(|(x, y)| (x - y).abs() <= REL)
        })
    }

    /// The outcome of a run in internal units, in the file's units ([`crate::grasp::scale`]).
    pub(crate) fn convert_to_file_units(&mut self, scale: &Scale) {
        for g in &mut self.grasps {
            g.effector.x = scale.length_to_file(g.effector.x);
            g.effector.y = scale.length_to_file(g.effector.y);
            g.opening = scale.length_to_file(g.opening);
        }
        self.max_violation = self.max_violation.map(|v| scale.length_to_file(v));
        if let Some([a, b]) = &self.jaws {
            self.jaws = Some([scale.points_to_file(a), scale.points_to_file(b)]);
        }
    }
}

/// Which run indices shard `index` of `count` runs: `index, index + count, ...`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardSpec {
    /// This shard's index, `0 <= index < count`.
    pub index: usize,
    /// The number of shards (>= 1).
    pub count: usize,
}

impl ShardSpec {
    /// The single shard that runs everything.
    pub fn whole() -> Self {
        Self { index: 0, count: 1 }
    }

    /// The run indices of this shard among `runs` runs (empty for an invalid spec).
    pub fn runs(&self, runs: usize) -> impl Iterator<Item = usize> {
        let (start, step) = if self.count == 0 || self.index >= self.count {
            (runs, 1)
        } else {
            (self.index, self.count)
        };
        (start..runs).step_by(step)
    }
}

/// A shard's kept outcomes and how many runs it did (what a shard writes for `effopt merge`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardOutcomes {
    /// Runs done.
    pub runs: usize,
    /// Sum of the runs' seconds.
    pub seconds: f64,
    /// The best outcomes in [`select`]'s order (at most `keep`).
    pub kept: Vec<RunOutcome>,
}

impl ShardOutcomes {
    /// Keeps the best `keep` of `outcomes`.
    pub fn from_outcomes(outcomes: Vec<RunOutcome>, keep: usize) -> Self {
        let runs = outcomes.len();
        let seconds = outcomes.iter().map(|o| o.seconds).sum();
        Self {
            runs,
            seconds,
            kept: best(outcomes, keep),
        }
    }

    /// Merges shards: the same as [`ShardOutcomes::from_outcomes`] over all their runs.
    pub fn merge(shards: Vec<ShardOutcomes>, keep: usize) -> Self {
        let runs = shards.iter().map(|s| s.runs).sum();
        let seconds = shards.iter().map(|s| s.seconds).sum();
        let all: Vec<RunOutcome> = shards.into_iter().flat_map(|s| s.kept).collect();
        Self {
            runs,
            seconds,
            kept: best(all, keep),
        }
    }
}

/// The best `keep` distinct designs in the total order of [`RunOutcome::order_key`]: an
/// outcome that is the [`RunOutcome::same_design`] as one before it is left out.
pub fn best(mut outcomes: Vec<RunOutcome>, keep: usize) -> Vec<RunOutcome> {
    outcomes.sort_by(|a, b| {
        let (ka, kb) = (a.order_key(), b.order_key());
        ka.0.cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(ka.2.cmp(&kb.2))
    });
    let mut kept: Vec<RunOutcome> = Vec::with_capacity(keep.min(outcomes.len()));
    for o in outcomes {
        if kept.len() == keep {
            break;
        }
        if !kept.iter().any(|k| k.same_design(&o)) {
            kept.push(o);
        }
    }
    kept
}

/// The result file of `outcomes` (all runs): the best `keep` distinct designs with a finite
/// cost and a measured violation, best first ([`best`]).
pub fn select(outcomes: &[RunOutcome], keep: usize) -> GraspSolution {
    let shard = ShardOutcomes::from_outcomes(outcomes.to_vec(), keep);
    select_merged(&shard)
}

/// The result file from a (merged) shard's kept outcomes: each with a finite cost becomes a
/// design with its own status, termination, residuals, jaws and, when it is not usable or has
/// no jaws, the reason.
pub fn select_merged(shard: &ShardOutcomes) -> GraspSolution {
    let solutions = shard
        .kept
        .iter()
        .filter_map(|o| {
            let cost = o.cost.filter(|c| c.is_finite())?;
            let max_violation = o.max_violation.filter(|v| v.is_finite())?;
            let reason = match (&o.failure, &o.jaw_error) {
                (Some(f), Some(j)) => Some(format!("{f}; {j}")),
                (Some(f), None) => Some(f.clone()),
                (None, Some(j)) => Some(j.clone()),
                (None, None) => None,
            };
            Some(GripperSolution {
                run: o.run,
                cost,
                status: o.status,
                complete: o.jaws.is_some(),
                termination: o.termination.clone(),
                residuals: o.residuals.clone(),
                iterations: o.iterations,
                linear_solver: o.linear_solver,
                max_violation,
                reason,
                grasps: o.grasps.clone(),
                jaws: o
                    .jaws
                    .as_ref()
                    .map(|[a, b]| [points_from_arrays(a), points_from_arrays(b)]),
            })
        })
        .collect();
    let mut solution = GraspSolution::new(shard.runs, shard.seconds, solutions);
    if solution.solutions.is_empty() {
        solution.infeasible = shard
            .kept
            .iter()
            .find(|o| o.status == Status::Infeasible)
            .and_then(|o| o.failure.clone());
        if solution.infeasible.is_none() {
            solution.failed = shard
                .kept
                .iter()
                .find_map(|o| o.failure.as_ref().map(|f| format!("run {}: {f}", o.run)));
        }
    }
    solution
}
