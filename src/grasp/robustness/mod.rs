//! How often a gripper design works when the world is not exactly as planned: a Monte Carlo
//! estimate over perturbed objects, object poses and jaws (beyond the thesis; its Sec. 4.2.3
//! names the problem: "slight changes to the object geometry, the effector geometry, or the
//! position of the effector relative to the object would prevent contact from being made as
//! planned", Figs. 3-14 and 3-15).
//!
//! # One sample
//!
//! A sample is one physical gripper and one instance of every object. The perturbations
//! ([`Perturbation`]), all normal with the given standard deviation:
//! - `shape`: every object vertex moves by independent noise in x and y, a fraction of the
//!   object's size (its bounding-box diagonal); a polygon that is no longer simple is drawn
//!   again;
//! - `position`, `rotation`: the object's pose relative to the effector, `E^-1 O`, moves by
//!   `(dx, dy)` (a fraction of the object's size) and `dtheta` (radians) about the object's
//!   origin;
//! - `opening`: the error of the opening at which the open gripper is placed around the
//!   object before it closes (a fraction of the object's size; half on each jaw);
//! - `jaw_shape`: every jaw vertex moves by independent noise (a fraction of the objects'
//!   size, [`crate::grasp::jaws::object_size`]), the same for all objects of the sample.
//!
//! Then for each object and each jaw: the jaw closes along its axis from far away until it
//! first touches the perturbed object (the exact polygon-against-polygon first contact of
//! [`closing`]); the object stays where it is (equivalently, a centering gripper whose object
//! slides along the closing axis: the relative geometry at first touch is the same). The
//! contacts made are where the jaw is within `tolerances.gap` of the object (the pads'
//! compliance). A planned contact (edge `e`, the design's `t`) is *made* when a contact point
//! lies on the perturbed edge `e` within the gap, at most `tolerances.slide` of the object's
//! size along it from the design's `t`, with a contact normal within `tolerances.normal`
//! radians of the edge's normal: a jaw vertex on the edge, or a jaw edge lying along it,
//! qualifies; the object's corner on a jaw edge at another angle does not (the force would act
//! along the jaw's normal, not the edge's: a different contact).
//!
//! The sample's object outcome, the first that applies:
//! 1. `penetration`: the object reaches behind a jaw's start (the jaw would hit it on the way
//!    in): the jaw's first-touch travel is below `-(clearance + opening error / 2)`;
//! 2. `wrong_contact`: a planned contact was not made and the jaw touched elsewhere;
//! 3. `contact_missed`: a planned contact was not made (its gap exceeds the tolerance, or the
//!    jaw passed the object);
//! 4. `unstable`: the grasp QP (Problem (3.1), or (3.5) at `+-` unit torque for torque-robust
//!    problems) on the contacts made, at their points and normals, has no solution;
//! 5. `success`, with its quality (internal units, as the design's `quality`).
//!
//! Contacts made beside all the planned ones are counted (`extra_contacts`) but do not fail
//! a sample: they only add support.
//!
//! # Reproducibility and threads
//!
//! Sample `i` draws every random number from a ChaCha8 generator seeded with `(seed, i)`, so
//! the report is the same for a seed whatever the thread count. Samples run in blocks handed
//! out in order; on a stop request the report covers the completed prefix of blocks.

pub mod closing;
pub mod expand;
pub mod report;
pub mod sample;

use std::sync::atomic::AtomicBool;

use nalgebra::Point2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::geometry::Pose;
use crate::grasp::jaws::object_size;
use crate::grasp::problem::GraspProblem;
use crate::grasp::qp::QpSettings;
use crate::grasp::scale::Scale;
use crate::grasp::solution::GripperSolution;

pub use report::{FailureCounts, ObjectRobustness, Quantiles, RobustnessReport, SuccessRate};
use sample::{ObjectOutcome, Planned, PlannedObject};

/// The perturbations of a sample (module docs); every field a standard deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Perturbation {
    /// Object vertex noise, fraction of the object's size. Default `0.01`.
    pub shape: f64,
    /// Object position noise relative to the effector, fraction of the object's size. Default
    /// `0.01`.
    pub position: f64,
    /// Object orientation noise relative to the effector, radians. Default `0.01`.
    pub rotation: f64,
    /// Error of the opening before closing, fraction of the object's size. Default `0.01`.
    pub opening: f64,
    /// Jaw vertex noise, fraction of the objects' size. Default `0.01`.
    pub jaw_shape: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            shape: 0.01,
            position: 0.01,
            rotation: 0.01,
            opening: 0.01,
            jaw_shape: 0.01,
        }
    }
}

impl Perturbation {
    /// No perturbation at all.
    pub fn none() -> Self {
        Self {
            shape: 0.0,
            position: 0.0,
            rotation: 0.0,
            opening: 0.0,
            jaw_shape: 0.0,
        }
    }

    fn fields(&self) -> [(&'static str, f64); 5] {
        [
            ("shape", self.shape),
            ("position", self.position),
            ("rotation", self.rotation),
            ("opening", self.opening),
            ("jaw_shape", self.jaw_shape),
        ]
    }
}

/// When a planned contact counts as made, and the approach (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// The gap that still counts as contact, fraction of the object's size. Default `0.005`.
    pub gap: f64,
    /// How far a made contact may lie along its edge from the planned `t`, fraction of the
    /// object's size. Default `0.1`.
    pub slide: f64,
    /// The largest angle between the contact normal and the planned edge's normal, radians.
    /// Default `0.2`.
    pub normal: f64,
    /// How far behind its planned place each jaw starts closing, fraction of the object's
    /// size. Default `0.05`.
    pub clearance: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            gap: 0.005,
            slide: 0.1,
            normal: 0.2,
            clearance: 0.05,
        }
    }
}

/// Settings of [`robustness`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RobustnessSettings {
    /// The perturbations.
    pub perturbation: Perturbation,
    /// The contact tolerances.
    pub tolerances: Tolerances,
    /// The grasp QP's solver settings.
    pub qp: QpSettings,
}

/// The outcome of one object in one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// The planned contacts were made and the grasp QP has a solution.
    Success,
    /// A planned contact was not made.
    ContactMissed,
    /// A planned contact was not made and the jaw touched elsewhere.
    WrongContact,
    /// The planned contacts were made but the grasp QP has no solution.
    Unstable,
    /// A jaw would hit the object on its way in.
    Penetration,
}

/// Errors of [`robustness`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RobustnessError {
    /// Zero samples asked for.
    #[error("the sample count must be at least 1")]
    NoSamples,
    /// The per-sample results would not fit in memory.
    #[error("{samples} samples of {objects} objects need {bytes} bytes of results, more than the {limit} allowed")]
    TooManySamples {
        /// Samples asked for.
        samples: usize,
        /// Objects per sample.
        objects: usize,
        /// Bytes needed (saturated).
        bytes: usize,
        /// The limit.
        limit: usize,
    },
    /// A perturbation or tolerance is negative or not finite.
    #[error("`{0}` must be finite and >= 0")]
    BadSetting(&'static str),
    /// The design does not fit the problem.
    #[error("{0}")]
    Shape(String),
    /// The design has no jaw polygons.
    #[error("the design has no jaw polygons (it is not complete)")]
    NoJaws,
}

/// The largest memory the per-sample results may take: 1 GiB.
pub const RESULT_MEMORY_LIMIT: usize = 1 << 30;

/// Samples per block handed to a thread.
const BLOCK: usize = 64;

/// Estimates the success probability of `design` for `problem` over `samples` perturbed
/// samples with `threads` threads (module docs). `stop` is polled before every sample.
///
/// # Errors
/// [`RobustnessError`] for bad settings, a design that does not fit the problem or has no
/// jaws, or a sample count whose results would not fit in [`RESULT_MEMORY_LIMIT`].
pub fn robustness(
    problem: &GraspProblem,
    design: &GripperSolution,
    settings: &RobustnessSettings,
    samples: usize,
    seed: u64,
    threads: usize,
    stop: &AtomicBool,
) -> Result<RobustnessReport, RobustnessError> {
    let planned = prepare(problem, design, settings, samples)?;
    let objects = planned.objects.len();
    let run = |i: usize, p: &Perturbation| {
        sample::run_sample(&planned, p, &settings.tolerances, &settings.qp, seed, i)
    };
    let nominal = run(0, &Perturbation::none());
    let outcomes = crate::stats::sample_blocks(samples, BLOCK, threads, stop, |i| {
        run(i, &settings.perturbation)
    });
    let done_samples = outcomes.len() / objects.max(1);
    let scale = Scale::of(problem);
    Ok(report::aggregate(
        &outcomes,
        &nominal,
        design,
        objects,
        report::Header {
            requested: samples,
            samples: done_samples,
            seed,
            stopped: done_samples < samples,
            perturbation: settings.perturbation,
            tolerances: settings.tolerances,
            length: scale.length,
        },
    ))
}

/// Checks the settings and the design and prepares the planned geometry in internal units.
fn prepare(
    problem: &GraspProblem,
    design: &GripperSolution,
    settings: &RobustnessSettings,
    samples: usize,
) -> Result<Planned, RobustnessError> {
    if samples == 0 {
        return Err(RobustnessError::NoSamples);
    }
    let t = settings.tolerances;
    for (name, v) in settings.perturbation.fields().into_iter().chain([
        ("gap", t.gap),
        ("slide", t.slide),
        ("normal", t.normal),
        ("clearance", t.clearance),
    ]) {
        if !(v.is_finite() && v >= 0.0) {
            return Err(RobustnessError::BadSetting(name));
        }
    }
    // Objects in auto mode: the contacts the design chose, as verify, render and export read
    // them.
    let problem = &crate::grasp::auto::resolve_recorded(problem, &design.grasps)
        .map_err(RobustnessError::Shape)?;
    let objects = problem.objects.len();
    let per_sample = objects.saturating_mul(std::mem::size_of::<ObjectOutcome>());
    let bytes = samples.saturating_mul(per_sample);
    if bytes > RESULT_MEMORY_LIMIT {
        return Err(RobustnessError::TooManySamples {
            samples,
            objects,
            bytes,
            limit: RESULT_MEMORY_LIMIT,
        });
    }
    if design.grasps.len() != objects {
        return Err(RobustnessError::Shape(format!(
            "the design has {} grasps but the problem has {objects} objects",
            design.grasps.len()
        )));
    }
    for (k, (g, o)) in design.grasps.iter().zip(&problem.objects).enumerate() {
        if g.t.len() != o.object.contacts.len() {
            return Err(RobustnessError::Shape(format!(
                "object {k}: the design has {} edge positions but the object has {} contacts",
                g.t.len(),
                o.object.contacts.len()
            )));
        }
        let finite = g
            .effector
            .to_array()
            .into_iter()
            .chain([g.opening])
            .chain(g.t.iter().copied());
        if !finite.into_iter().all(|v| v.is_finite()) {
            return Err(RobustnessError::Shape(format!(
                "object {k}: the design has a non-finite value"
            )));
        }
    }
    let jaws = design.jaws.as_ref().ok_or(RobustnessError::NoJaws)?;
    if jaws.iter().any(|j| j.len() < 3) {
        return Err(RobustnessError::NoJaws);
    }
    let scale = Scale::of(problem);
    let internal = scale.to_internal(problem);
    let grasps: Vec<_> = design
        .configurations()
        .iter()
        .map(|g| scale.grasp_to_internal(g))
        .collect();
    let to_points = |v: &[Point2<f64>]| scale.vertices_to_internal(v);
    let planned_objects = internal
        .objects
        .iter()
        .zip(&grasps)
        .map(|(o, g)| {
            let mut object = o.object.clone();
            for (c, &t) in object.contacts.iter_mut().zip(&g.t) {
                c.t = t;
            }
            let (lo, hi) = object.polygon.bounds();
            let in_effector: Pose = g.effector.inverse().compose(&o.pose);
            PlannedObject {
                object,
                in_effector,
                opening: g.opening,
                size: (hi - lo).norm(),
            }
        })
        .collect();
    Ok(Planned {
        objects: planned_objects,
        jaws: [to_points(&jaws[0]), to_points(&jaws[1])],
        size: object_size(&internal),
        friction: internal.friction,
        preload: internal.preload,
        wrench: internal.wrench,
        torque_robust: internal.torque_robust,
    })
}
