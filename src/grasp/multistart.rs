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

use std::time::Instant;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::{rotation, Pose};
use crate::grasp::config::ObjectGrasp;
use crate::grasp::cost::{file_cost_terms, PlacementCost};
use crate::grasp::jaws::{build_jaws, JawError, JawSettings};
use crate::grasp::nlp::{max_diameter, GraspNlp, GraspSettings};
use crate::grasp::problem::GraspProblem;
use crate::grasp::qp::{GraspQp, Preload};
use crate::grasp::solution::{GraspRecord, GraspSolution, GripperSolution};
use crate::nlp::stall::{Stall, StallDetector, StallSettings};
use crate::nlp::{Solver, SolverOptions, Status};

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

/// As [`run_with_terms`], with any panic outside the solver's callbacks (start construction,
/// reporting) caught as well: the run is `failed`, its [`RunOutcome::failure`] says so, and
/// the caller's other runs carry on.
pub fn run_isolated(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
) -> RunOutcome {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_with_terms(problem, run, settings, terms)
    })) {
        Ok(o) => o,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".to_owned());
            RunOutcome::failed(problem, run, format!("the run panicked: {msg}"))
        }
    }
}

/// The random generator of run `run` of a problem with seed `seed`.
pub fn run_rng(seed: u64, run: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&(run as u64).to_le_bytes());
    bytes[16..24].copy_from_slice(b"effoptGr");
    ChaCha8Rng::from_seed(bytes)
}

/// A start: the NLP variables and how they were made.
#[derive(Debug, Clone, PartialEq)]
pub struct Start {
    /// Per-object configurations.
    pub grasps: Vec<ObjectGrasp>,
    /// The report.
    pub report: StartReport,
}

/// Builds run `run`'s start (deterministic in `(problem.seed, run)`).
pub fn make_start(problem: &GraspProblem, run: usize, settings: &MultistartSettings) -> Start {
    let mut rng = run_rng(problem.seed, run);
    let s = &settings.start;
    let diameter = max_diameter(problem);
    let mut attempts = Vec::new();
    let mut infeasible = Vec::new();
    // Per object: relative orientation phi = theta_E - theta_O and t.
    let mut phis = Vec::new();
    let mut ts = Vec::new();
    for (k, o) in problem.objects.iter().enumerate() {
        let t: Vec<f64> = o
            .object
            .contacts
            .iter()
            .zip(&o.t_given)
            .map(|(c, &given)| {
                if given {
                    c.t
                } else {
                    rng.random_range(0.2..0.8)
                }
            })
            .collect();
        let mut axis = nalgebra::Vector2::zeros();
        for c in &o.object.contacts {
            axis += o.object.inward_normal(c.edge) * c.jaw.closing_sign();
        }
        let phi0 = axis.y.atan2(axis.x);
        let mut qps = qps_of(problem, k, &settings.nlp);
        let feasible =
            |phi: f64, qps: &mut [GraspQp]| qps.iter_mut().all(|q| q.grasp_metric(phi, &t).is_ok());
        let mut found = None;
        let mut tries = 0;
        for a in 0..s.jitter_attempts {
            tries += 1;
            let scale = s.theta_jitter * (1.0 - a as f64 / s.jitter_attempts as f64);
            let phi = phi0 + scale * rng.random_range(-1.0..1.0);
            if feasible(phi, &mut qps) {
                found = Some(phi);
                break;
            }
        }
        if found.is_none() {
            for _ in 0..s.random_attempts {
                tries += 1;
                let phi = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                if feasible(phi, &mut qps) {
                    found = Some(phi);
                    break;
                }
            }
        }
        attempts.push(tries);
        if found.is_none() {
            infeasible.push(k);
        }
        phis.push(found.unwrap_or(phi0));
        ts.push(t);
    }
    // Vertical stacking in a random order with random gaps (E frame y axis).
    let n = problem.objects.len();
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        order.swap(i, j);
    }
    let mut grasps: Vec<Option<ObjectGrasp>> = vec![None; n];
    let mut y = 0.0;
    for &k in &order {
        let o = &problem.objects[k];
        let r = rotation(phis[k]);
        let (mut xmin, mut xmax, mut ymin, mut ymax) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for v in o.object.polygon.vertices() {
            let p = r * v.coords;
            xmin = xmin.min(p.x);
            xmax = xmax.max(p.x);
            ymin = ymin.min(p.y);
            ymax = ymax.max(p.y);
        }
        // Object origin in E: centred between the jaws, its bottom at the stack height y.
        let o_e = nalgebra::Vector2::new(-0.5 * (xmin + xmax), y - ymin);
        y += (ymax - ymin) + s.max_gap * diameter * rng.random::<f64>();
        let theta_e = o.pose.theta + phis[k];
        let p_e = o.pose.translation() - rotation(theta_e) * o_e;
        grasps[k] = Some(ObjectGrasp {
            effector: Pose::new(p_e.x, p_e.y, theta_e),
            opening: xmax - xmin,
            t: ts[k].clone(),
        });
    }
    // Centre the stack on the jaw frames' origins (where J_PC pulls the contacts).
    let mut grasps: Vec<ObjectGrasp> = grasps
        .into_iter()
        .map(|g| g.expect("every object placed"))
        .collect();
    for g in &mut grasps {
        let shift = rotation(g.effector.theta) * nalgebra::Vector2::new(0.0, 0.5 * y);
        g.effector.x += shift.x;
        g.effector.y += shift.y;
    }
    Start {
        grasps,
        report: StartReport {
            feasible: infeasible.is_empty(),
            attempts,
            infeasible_objects: infeasible,
        },
    }
}

fn qps_of(problem: &GraspProblem, k: usize, settings: &GraspSettings) -> Vec<GraspQp> {
    let o = &problem.objects[k].object;
    let mk = |p, w| GraspQp::new(o, problem.friction, p, w, &settings.qp).ok();
    let list = if problem.torque_robust {
        vec![
            mk(Preload::Free, [0.0, 0.0, 1.0]),
            mk(Preload::Free, [0.0, 0.0, -1.0]),
        ]
    } else {
        vec![mk(Preload::Fixed(problem.preload), problem.wrench)]
    };
    list.into_iter().flatten().collect()
}

/// The Ipopt options of a run.
pub fn solver_options(settings: &GraspSettings) -> SolverOptions {
    SolverOptions::default()
        .max_iterations(settings.max_iterations)
        .tolerance(settings.tolerance)
        .number("constr_viol_tol", settings.constraint_tolerance)
        .string("mu_strategy", "adaptive")
        // The metric and the swept signed distances are not smooth everywhere (Secs. 3.3-3.4):
        // end at a feasible point where the cost has stopped changing.
        .stall_acceptance(settings.constraint_tolerance, 1e-6, 1e-6, 10)
        // The limited-memory Hessian folded into one extended augmented system instead of
        // Sherman-Morrison: one MUMPS solve per direction instead of one per stored pair, and
        // MUMPS 5.5 pays a large fixed cost per call on these small systems (measured: 1.7x
        // faster runs on the compact example, same costs).
        .string("limited_memory_aug_solver", "extended")
}

/// Runs NLP run `run` of `problem`: builds its start, solves Problem (3.4), and reports.
/// No printing, no processes; deterministic in `(problem.seed, run)`.
pub fn run(problem: &GraspProblem, run: usize, settings: &MultistartSettings) -> RunOutcome {
    run_with_terms(problem, run, settings, file_cost_terms(problem))
}

/// As [`run`], with the user's own `J_P` terms instead of the file's `cost` (summed, weighted by
/// the problem's `cost_weight`; see [`GraspNlp::with_cost_terms`]). A term that panics inside
/// an evaluation ends the run as `failed` with the panic's message in
/// [`RunOutcome::failure`] (the solver catches it at the C boundary).
pub fn run_with_terms(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
) -> RunOutcome {
    let clock = Instant::now();
    let start = make_start(problem, run, settings);
    let failed =
        |report: StartReport, grasps: Vec<GraspRecord>, clock: Instant, why: String| RunOutcome {
            run,
            status: Status::Failed,
            cost: None,
            max_violation: None,
            grasps,
            iterations: 0,
            seconds: clock.elapsed().as_secs_f64(),
            qp_seconds: 0.0,
            geometry_seconds: 0.0,
            start: report,
            failure: Some(why),
        };
    let records = |grasps: &[ObjectGrasp], q: &[Option<f64>]| -> Vec<GraspRecord> {
        grasps
            .iter()
            .zip(q)
            .map(|(g, &quality)| GraspRecord {
                effector: g.effector.to_array(),
                opening: g.opening,
                t: g.t.clone(),
                quality,
            })
            .collect()
    };
    let none = vec![None; start.grasps.len()];
    if !start.report.feasible {
        let why = format!(
            "no QP-feasible start for objects {:?}",
            start.report.infeasible_objects
        );
        return failed(start.report, records(&start.grasps, &none), clock, why);
    }
    let layout = crate::grasp::nlp::points::VariableLayout::new(problem);
    let mut x0 = vec![0.0; layout.len()];
    layout.write(&start.grasps, &mut x0);
    let mut nlp = match GraspNlp::with_cost_terms(problem, &settings.nlp, x0, terms) {
        Ok(n) => n,
        Err(e) => {
            let why = format!("the NLP could not be set up: {e}");
            return failed(start.report, records(&start.grasps, &none), clock, why);
        }
    };
    let solver = Solver::new(solver_options(&settings.nlp));
    let mut stall =
        StallDetector::new(StallSettings::default()).with_best_feasible(nlp.best_feasible_handle());
    let result = match solver.solve(&mut nlp, Some(&mut stall)) {
        Ok(r) => r,
        Err(e) => {
            let why = format!("the solver stopped: {e}");
            return failed(start.report, records(&start.grasps, &none), clock, why);
        }
    };
    // The answer: Ipopt's last iterate, or the cheapest feasible point evaluated on the way
    // when that is better (on the non-smooth ridges the last iterate is often a zigzag's
    // infeasible side, see `crate::nlp::stall`). Both are measured exactly (Eq. (3.3)).
    let mut candidates = vec![result.x];
    if let Some((x, _)) = nlp.best_feasible() {
        candidates.push(x.to_vec());
    }
    let tol = settings.nlp.constraint_tolerance;
    let mut chosen: Option<(Vec<f64>, Option<f64>, Option<f64>)> = None;
    for x in candidates {
        let cost = crate::nlp::NlpProblem::objective(&mut nlp, &x).ok();
        let violation = nlp.max_violation(&x);
        let max_violation = violation.is_finite().then_some(violation);
        let rank = |c: Option<f64>, v: Option<f64>| {
            let feasible = c.is_some() && v.is_some_and(|v| v <= tol);
            (!feasible, c.unwrap_or(f64::INFINITY))
        };
        let better = chosen
            .as_ref()
            .is_none_or(|(_, c, v)| rank(cost, max_violation) < rank(*c, *v));
        if better {
            chosen = Some((x, cost, max_violation));
        }
    }
    let Some((x, cost, max_violation)) = chosen else {
        let why = "Ipopt returned no point".to_owned();
        return failed(start.report, records(&start.grasps, &none), clock, why);
    };
    let grasps = nlp.layout().grasps(&x);
    let quality = nlp.object_metrics(&x);
    let feasible = cost.is_some() && max_violation.is_some_and(|v| v <= tol);
    // Solved: Ipopt converged (to `tol`, or by the stall acceptance of `solver_options`), or
    // the best feasible cost reached a plateau; and the reported point is feasible.
    let status = match (result.status, stall.verdict()) {
        (_, Some(Stall::NoStep)) => Status::NotConverged,
        (_, Some(Stall::Plateau)) | (Status::Solved, None) if feasible => Status::Solved,
        (Status::Solved, _) | (_, Some(Stall::Plateau)) => Status::NotConverged,
        (other, None) => other,
    };
    let stats = nlp.stats();
    RunOutcome {
        run,
        status,
        cost,
        max_violation,
        grasps: records(&grasps, &quality),
        iterations: result.iterations,
        seconds: clock.elapsed().as_secs_f64(),
        qp_seconds: stats.qp_seconds,
        geometry_seconds: stats.geometry_seconds,
        start: start.report,
        failure: None,
    }
}
