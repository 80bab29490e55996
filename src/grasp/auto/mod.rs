//! Contacts chosen by the program (`contacts = "auto"`), beyond the thesis: its Sec. 4.2.1 names
//! the fixed contact-edge correspondence as the main restriction of the gripper design, a
//! discrete (mixed-integer) choice. Here the discrete part is split from the continuous one:
//!
//! 1. **Candidates** ([`candidates`]). For an object with `n_j` contacts on jaw `j`, a *jaw
//!    placement* is one edge holding all `n_j` contacts (a face contact), or, for `n_j >= 2`,
//!    two distinct edges sharing them (two adjacent edges: a contact at the vertex between
//!    them, the jaw wrapping the corner; two other edges: a stepped jaw). A candidate is a
//!    placement per jaw on disjoint edges. Each is screened by the grasp QP (3.1) (Problem
//!    (3.5) at `w = [0, 0, +-1]` for a torque-robust problem, summed, as the NLP's cost does)
//!    over a grid of [`AutoSettings::orientations`] jaw orientations relative to the object,
//!    refined around the best one ([`AutoSettings::refinements`]), at fixed edge positions
//!    (evenly spread: `t = i / (m + 1)` for `m` contacts on an edge). An
//!    orientation is tried only where every contact is *reachable*: its inward normal has a
//!    positive component along its jaw's closing direction and the ray from it towards its
//!    jaw (against the closing direction) leaves the object without crossing it (the jaws
//!    translate along their closing axis, Sec. 3.3). A candidate's score is its best (lowest)
//!    grasp metric over the grid; the best [`AutoSettings::keep`] candidates are kept, ties
//!    broken by the edges' order, so the list is deterministic.
//! 2. **Assignments** ([`assign`]). Every run of the multi-start takes one candidate per auto
//!    object as part of its start ([`Strategy`]: by default the best-screened one; sampled
//!    strategies draw from the run's own random stream, seed and run index only), so `--jobs`
//!    and `--shard` give the same result. A run starts from its candidates' screened
//!    orientations and edge positions ([`crate::grasp::multistart::make_start_from`]).
//!    [`rounds`] is an outer loop over runs instead: a sampled first round, then the first
//!    round's best assignments.
//!
//! An object with no candidate admits no stable grasp with its contact counts: every run of the
//! problem is then `infeasible` with that reason.
//!
//! The candidates depend only on the problem, so each process computes them once per problem
//! and keeps them ([`plan`], a small process-wide cache).

mod assign;
pub mod rounds;
mod screen;

pub use assign::{assign, assignment_rng, recorded, resolve, resolve_recorded, Strategy};
pub use screen::{candidates, count_assignments, AssignmentCount, Candidate};

use std::sync::{Arc, Mutex};

use crate::grasp::problem::GraspProblem;
use crate::grasp::qp::QpSettings;

/// Settings of the candidate screen and of the drawing of assignments.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoSettings {
    /// Jaw orientations of the screen's grid, evenly spaced over the full turn. Default `24`
    /// (15 degrees).
    pub orientations: usize,
    /// Halvings of the grid step around each candidate's best grid orientation (two QPs
    /// each, one step either side). Default `3`: the best orientation to within 1.9 degrees.
    pub refinements: usize,
    /// Candidates kept per object. Default `8`.
    pub keep: usize,
    /// How each run draws its assignment. Default [`Strategy::Best`] (docs/auto-contacts.md:
    /// it gave the better design on two of the three examples).
    pub strategy: Strategy,
    /// The QP solver's settings.
    pub qp: QpSettings,
}

impl Default for AutoSettings {
    fn default() -> Self {
        Self {
            orientations: 24,
            refinements: 3,
            keep: 8,
            strategy: Strategy::Best,
            qp: QpSettings::default(),
        }
    }
}

/// The candidates of every object of a problem: `None` for a hand-placed object, else the kept
/// candidates best first (empty when the object admits no stable grasp).
#[derive(Debug, Clone, PartialEq)]
pub struct AutoPlan {
    /// Per object.
    pub objects: Vec<Option<Vec<Candidate>>>,
}

impl AutoPlan {
    /// Whether any object is in auto mode.
    pub fn is_auto(&self) -> bool {
        self.objects.iter().any(Option::is_some)
    }

    /// The objects that admit no stable grasp, with why, in words.
    pub fn infeasible(&self, problem: &GraspProblem, settings: &AutoSettings) -> Option<String> {
        let parts: Vec<String> = self
            .objects
            .iter()
            .enumerate()
            .filter(|(_, c)| c.as_ref().is_some_and(Vec::is_empty))
            .map(|(k, _)| {
                let per_jaw = problem.objects[k].auto.map(|a| a.per_jaw).unwrap_or([0, 0]);
                format!(
                    "object {k} admits no stable grasp: no edge or vertex assignment of \
                     {} + {} contacts is QP-feasible at any of {} orientations (mu = {})",
                    per_jaw[0], per_jaw[1], settings.orientations, problem.friction
                )
            })
            .collect();
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// The plan of `problem` (in internal units, [`crate::grasp::scale`]), computed once per
/// process and problem: a later call with an equal problem and screen settings returns the same
/// plan.
pub fn plan(problem: &GraspProblem, settings: &AutoSettings) -> Arc<AutoPlan> {
    // Few problems are solved per process; the last few plans are enough.
    const CACHED: usize = 8;
    static CACHE: Mutex<Vec<(String, Arc<AutoPlan>)>> = Mutex::new(Vec::new());
    let key = plan_key(problem, settings);
    if let Ok(cache) = CACHE.lock() {
        if let Some((_, p)) = cache.iter().find(|(k, _)| *k == key) {
            return Arc::clone(p);
        }
    }
    let objects = (0..problem.objects.len())
        .map(|k| {
            problem.objects[k]
                .auto
                .map(|_| candidates(problem, k, settings))
        })
        .collect();
    let plan = Arc::new(AutoPlan { objects });
    if let Ok(mut cache) = CACHE.lock() {
        if cache.len() >= CACHED {
            cache.remove(0);
        }
        cache.push((key, Arc::clone(&plan)));
    }
    plan
}

/// Everything the candidates depend on, exactly (`{:?}` of `f64` round-trips).
fn plan_key(problem: &GraspProblem, settings: &AutoSettings) -> String {
    let objects: Vec<_> = problem
        .objects
        .iter()
        .map(|o| (o.auto, &o.object.vertices_as_written))
        .collect();
    format!(
        "{:?}",
        (
            objects,
            problem.friction,
            problem.preload,
            problem.wrench,
            problem.torque_robust,
            settings.orientations,
            settings.refinements,
            settings.keep,
            &settings.qp
        )
    )
}
