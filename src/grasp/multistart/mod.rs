//! Multi-start solving of Problem (3.4) (thesis Sec. 3.1.2): many NLP runs from randomized
//! starts, the best `keep` reported.
//!
//! Reproducibility: run `r` draws every random number from a ChaCha8 generator seeded with the
//! problem's `seed` and `r` only ([`run_rng`]), so a run's result does not depend on which
//! process, shard or order runs it. [`select`] orders outcomes totally (feasible first, then
//! cost, then run index), so keeping each shard's best `keep` and selecting again over the
//! union ([`ShardOutcomes::merge`]) gives exactly the single-machine result.
//!
//! Starts (Sec. 3.4: Ipopt stays QP-feasible only when it starts so). Per object, the effector
//! orientation relative to the object is built from the contacts' normals: the closing axis
//! `a` is the normalized sum of `s_j n_i` (jaw 0's inward normals should point along `+x` of
//! `E`, jaw 1's along `-x`); it is jittered randomly and accepted when every grasp QP of the
//! object is feasible, with shrinking jitter, then uniformly random orientations as fallback.
//! The contacts' `t` are the file's guesses where given, else uniform in `[0.2, 0.8]`. The
//! vertical coordinates are randomized (Sec. 3.3: the vertical order of the objects in the jaw
//! frames does not change during a solve): the objects are stacked along `E`'s y axis in a
//! random order with random gaps, each centred between the jaws, the opening equal to the
//! object's width along the closing axis.
//!
//! Layout: this module holds the settings, the outcome of a run and the selection of the best
//! outcomes (shards and merge included); the `start` module builds a run's start
//! ([`make_start`]); the `run` module solves one run (the stall detection, the choice of the
//! reported point, the status: [`run_with_terms`], [`final_status`]).

mod run;
mod start;

pub use run::{final_status, run, run_isolated, run_with_terms, solver_options};
pub use start::{make_start, run_rng, Start};

use serde::{Deserialize, Serialize};

use crate::grasp::jaws::{build_jaws, JawError, JawSettings};
use crate::grasp::nlp::GraspSettings;
use crate::grasp::problem::GraspProblem;
use crate::grasp::solution::{GraspRecord, GraspSolution, GripperSolution};
use crate::nlp::Status;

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
    /// The status (never `solved` when `max_violation` exceeds the tolerance).
    pub status: Status,
    /// The objective (3.4a) at the result; `None` when it could not be evaluated.
    pub cost: Option<f64>,
    /// Largest non-penetration violation; `None` when the swept shapes could not be formed.
    pub max_violation: Option<f64>,
    /// Per-object grasps at the result.
    pub grasps: Vec<GraspRecord>,
    /// Ipopt iterations.
    pub iterations: usize,
    /// Seconds of the whole run (start construction included).
    pub seconds: f64,
    /// Seconds inside the grasp QPs.
    pub qp_seconds: f64,
    /// Seconds in swept shapes and signed distances.
    pub geometry_seconds: f64,
    /// How the start was made.
    pub start: StartReport,
    /// Why the run failed (status `failed`): no QP-feasible start, an NLP that could not be
    /// set up, a solver error or a panic, a dead worker process. `None` otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

impl RunOutcome {
    /// The outcome of run `run` of `problem` that produced nothing, failed for `why`.
    pub fn failed(problem: &GraspProblem, run: usize, why: impl Into<String>) -> Self {
        RunOutcome {
            run,
            status: Status::Failed,
            cost: None,
            max_violation: None,
            grasps: Vec::new(),
            iterations: 0,
            seconds: 0.0,
            qp_seconds: 0.0,
            geometry_seconds: 0.0,
            start: StartReport {
                feasible: false,
                attempts: vec![0; problem.objects.len()],
                infeasible_objects: Vec::new(),
            },
            failure: Some(why.into()),
        }
    }

    /// Whether the outcome is a valid gripper: finite cost and constraints within `tolerance`.
    pub fn is_feasible(&self, tolerance: f64) -> bool {
        self.cost.is_some_and(f64::is_finite) && self.max_violation.is_some_and(|v| v <= tolerance)
    }

    /// The total order of [`select`]: feasible first, then cost, then run index.
    pub fn order_key(&self, tolerance: f64) -> (u8, f64, usize) {
        let class = if self.is_feasible(tolerance) {
            0
        } else if self.cost.is_some_and(f64::is_finite) {
            1
        } else {
            2
        };
        (class, self.cost.unwrap_or(f64::INFINITY), self.run)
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
    pub fn from_outcomes(outcomes: Vec<RunOutcome>, keep: usize, tolerance: f64) -> Self {
        let runs = outcomes.len();
        let seconds = outcomes.iter().map(|o| o.seconds).sum();
        Self {
            runs,
            seconds,
            kept: best(outcomes, keep, tolerance),
        }
    }

    /// Merges shards: the same as [`ShardOutcomes::from_outcomes`] over all their runs.
    pub fn merge(shards: Vec<ShardOutcomes>, keep: usize, tolerance: f64) -> Self {
        let runs = shards.iter().map(|s| s.runs).sum();
        let seconds = shards.iter().map(|s| s.seconds).sum();
        let all: Vec<RunOutcome> = shards.into_iter().flat_map(|s| s.kept).collect();
        Self {
            runs,
            seconds,
            kept: best(all, keep, tolerance),
        }
    }
}

/// The best `keep` outcomes in the total order of [`RunOutcome::order_key`].
pub fn best(mut outcomes: Vec<RunOutcome>, keep: usize, tolerance: f64) -> Vec<RunOutcome> {
    outcomes.sort_by(|a, b| {
        let (ka, kb) = (a.order_key(tolerance), b.order_key(tolerance));
        ka.0.cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(ka.2.cmp(&kb.2))
    });
    outcomes.truncate(keep);
    outcomes
}

/// The result file of `outcomes` (all runs, or shards' merged `kept` with `runs` set by
/// [`select_merged`]): the best `keep` outcomes with a finite cost, sorted best first.
/// Jaw polygons are not built here (the `jaws` field stays `None`; see [`attach_jaws`]).
pub fn select(outcomes: &[RunOutcome], keep: usize, tolerance: f64) -> GraspSolution {
    let shard = ShardOutcomes::from_outcomes(outcomes.to_vec(), keep, tolerance);
    select_merged(&shard)
}

/// The result file from a (merged) shard's kept outcomes.
pub fn select_merged(shard: &ShardOutcomes) -> GraspSolution {
    let solutions = shard
        .kept
        .iter()
        .filter_map(|o| {
            let cost = o.cost.filter(|c| c.is_finite())?;
            Some(GripperSolution {
                cost,
                status: o.status,
                max_violation: o.max_violation.unwrap_or(f64::MAX),
                grasps: o.grasps.clone(),
                jaws: None,
            })
        })
        .collect();
    GraspSolution::new(shard.runs, shard.seconds, solutions)
}

/// Builds each solution's two jaw polygons (Sec. 3.1.2, steps 1-4, [`crate::grasp::jaws`])
/// and stores them in its `jaws` field (each in its own jaw frame); returns, per solution, the
/// jaw error where they could not be built (then `jaws` stays `None`).
pub fn attach_jaws(
    problem: &GraspProblem,
    solution: &mut GraspSolution,
    settings: &JawSettings,
) -> Vec<Option<JawError>> {
    solution
        .solutions
        .iter_mut()
        .map(|s| {
            let grasps = s.configurations();
            match build_jaws(problem, &grasps, settings) {
                Ok([a, b]) => {
                    s.jaws = Some([a.vertices, b.vertices]);
                    None
                }
                Err(e) => Some(e),
            }
        })
        .collect()
}
