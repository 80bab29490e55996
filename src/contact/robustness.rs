//! How well a contact-trajectory effector (thesis Chapter 2) keeps its planned contacts when
//! the world is not exactly as planned: a Monte Carlo estimate over perturbed effector poses
//! and object shapes (beyond the thesis; its Sec. 4.2.3).
//!
//! A sample perturbs, all by normal noise of the given standard deviation:
//! - the object's shape: every vertex of every distinct object polygon (steps sharing a
//!   polygon share its noise: one physical object) by `shape` times the objects' size (the
//!   largest bounding-box diagonal over the steps), in x and y;
//! - the effector pose of every step, independently: `(dx, dy)` by `position` times the size,
//!   `dtheta` by `rotation` radians.
//!
//! At each step `k` the perturbed object is placed in the perturbed effector frame,
//! `E'[k]^-1 O[k]`, and for each contact `i` the signed distance of the effector's surface
//! point `p_i^E[k]` (the solution's `surfaces`) to it is taken: positive is a gap between the
//! planned contact and the object, negative a penetration. The step's penetration depth is the
//! deepest any surface point (all contacts, all steps' surface points) lies inside the object.
//! A step *keeps contact* in a sample when every contact's gap is at most `tolerance` times
//! the size and the penetration depth too.
//!
//! Sample `s` draws every number from a ChaCha8 generator seeded with `(seed, s)`: the report
//! is the same for a seed whatever the thread count.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use nalgebra::Point2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::contact::problem::ContactProblem;
use crate::contact::solution::ContactSolution;
use crate::geometry::polygon::boundary_distance;
use crate::geometry::Pose;
use crate::stats::{normal, Quantiles, SuccessRate};

/// The perturbations of a contact-effector sample (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactPerturbation {
    /// Object vertex noise, fraction of the objects' size. Default `0.002`.
    pub shape: f64,
    /// Effector position noise per step, fraction of the objects' size. Default `0.002`.
    pub position: f64,
    /// Effector orientation noise per step, radians. Default `0.002`.
    pub rotation: f64,
    /// Gap and depth that still count as keeping contact, fraction of the size. Default
    /// `0.005`.
    pub tolerance: f64,
}

/// The defaults: noise of 0.002 (of the size, and radians) against a tolerance of 0.005, so
/// that a contact's gap stays within the tolerance in about 98% of the steps and the share of
/// samples keeping every step tells designs apart (2026-12-17, 400 samples: cam 0.63, pickup 1
/// 0.35, square slide 0.16, jar 2 0.04; at the gripper's 0.01 every one reads 0.000, at 0.001
/// every one 0.99-1.00).
impl Default for ContactPerturbation {
    fn default() -> Self {
        Self {
            shape: 0.002,
            position: 0.002,
            rotation: 0.002,
            tolerance: 0.005,
        }
    }
}

/// Errors of [`robustness`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContactRobustnessError {
    /// Zero samples asked for.
    #[error("the sample count must be at least 1")]
    NoSamples,
    /// The per-sample results would not fit in memory.
    #[error("{samples} samples need {bytes} bytes of results, more than the {limit} allowed")]
    TooManySamples {
        /// Samples asked for.
        samples: usize,
        /// Bytes needed (saturated).
        bytes: usize,
        /// The limit.
        limit: usize,
    },
    /// A perturbation is negative or not finite.
    #[error("`{0}` must be finite and >= 0")]
    BadSetting(&'static str),
    /// The solution does not fit the problem.
    #[error("{0}")]
    Shape(String),
}

/// One step of the report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRobustness {
    /// The gaps of every contact over the samples (file units).
    pub gap: Quantiles,
    /// The penetration depth over the samples (file units).
    pub penetration: Quantiles,
    /// Samples in which the step kept contact.
    pub in_contact: SuccessRate,
}

/// `robustness.json` of a contact problem.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactRobustnessReport {
    /// Always `"contact-robustness"`.
    pub kind: String,
    /// Samples asked for.
    pub requested: usize,
    /// Samples done (fewer only when stopped).
    pub samples: usize,
    /// The seed.
    pub seed: u64,
    /// Whether a stop request ended the run early.
    pub stopped: bool,
    /// The perturbations.
    pub perturbation: ContactPerturbation,
    /// The objects' size the fractions refer to (file units).
    pub size: f64,
    /// Samples in which every step kept contact.
    pub all_steps: SuccessRate,
    /// Per step `k = 0..=N_t`.
    pub steps: Vec<StepRobustness>,
}

/// The largest memory the per-sample results may take: 1 GiB.
pub const RESULT_MEMORY_LIMIT: usize = 1 << 30;

const BLOCK: usize = 32;

/// Signed distance from `p` to the polygon `v` (negative inside; crossing-number test).
fn signed_distance(v: &[Point2<f64>], p: &Point2<f64>) -> f64 {
    let mut inside = false;
    let n = v.len();
    for i in 0..n {
        let (a, b) = (v[i], v[(i + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (b.x - a.x) * (p.y - a.y) / (b.y - a.y) {
            inside = !inside;
        }
    }
    let d = boundary_distance(v, p);
    if inside {
        -d
    } else {
        d
    }
}

/// Estimates how well `solution`'s effector keeps its contacts (module docs) over `samples`
/// samples with `threads` threads; `stop` is polled before every sample.
///
/// # Errors
/// [`ContactRobustnessError`] for bad settings, a solution of the wrong shape, or results
/// that would not fit in [`RESULT_MEMORY_LIMIT`].
pub fn robustness(
    problem: &ContactProblem,
    solution: &ContactSolution,
    p: &ContactPerturbation,
    samples: usize,
    seed: u64,
    threads: usize,
    stop: &AtomicBool,
) -> Result<ContactRobustnessReport, ContactRobustnessError> {
    if samples == 0 {
        return Err(ContactRobustnessError::NoSamples);
    }
    for (name, v) in [
        ("shape", p.shape),
        ("position", p.position),
        ("rotation", p.rotation),
        ("tolerance", p.tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(ContactRobustnessError::BadSetting(name));
        }
    }
    let steps = problem.steps.len();
    let n_c = problem.num_contacts();
    if solution.effector.len() != steps
        || solution.surfaces.len() != n_c
        || solution.surfaces.iter().any(|s| s.len() != steps)
    {
        return Err(ContactRobustnessError::Shape(format!(
            "the solution must have {steps} effector poses and {n_c} surfaces of {steps} points"
        )));
    }
    let per_sample = steps.saturating_mul(n_c + 1).saturating_mul(8);
    let bytes = samples.saturating_mul(per_sample);
    if bytes > RESULT_MEMORY_LIMIT {
        return Err(ContactRobustnessError::TooManySamples {
            samples,
            bytes,
            limit: RESULT_MEMORY_LIMIT,
        });
    }
    let size = problem
        .steps
        .iter()
        .map(|s| {
            let (lo, hi) = s.object.bounds();
            (hi - lo).norm()
        })
        .fold(f64::MIN_POSITIVE, f64::max);
    // Distinct polygons: the index of the first step with the same one.
    let owner: Vec<usize> = (0..steps)
        .map(|k| {
            (0..=k)
                .find(|&j| Arc::ptr_eq(&problem.steps[j].object, &problem.steps[k].object))
                .unwrap_or(k)
        })
        .collect();
    let surface: Vec<Point2<f64>> = solution
        .surfaces
        .iter()
        .flatten()
        .map(|q| Point2::new(q[0], q[1]))
        .collect();
    let run = |s: usize| -> Vec<f64> {
        let mut rng = sample_rng(seed, s);
        let shapes: Vec<Option<Vec<Point2<f64>>>> = (0..steps)
            .map(|k| {
                (owner[k] == k).then(|| {
                    problem.steps[k]
                        .object
                        .vertices()
                        .iter()
                        .map(|v| {
                            let sd = p.shape * size;
                            Point2::new(v.x + sd * normal(&mut rng), v.y + sd * normal(&mut rng))
                        })
                        .collect()
                })
            })
            .collect();
        let mut out = Vec::with_capacity(steps * (n_c + 1));
        for (k, step) in problem.steps.iter().enumerate() {
            let e = solution.effector[k];
            let e = Pose::new(
                e.x + p.position * size * normal(&mut rng),
                e.y + p.position * size * normal(&mut rng),
                e.theta + p.rotation * normal(&mut rng),
            );
            let m = e.inverse().compose(&step.pose);
            let placed: Vec<Point2<f64>> = shapes[owner[k]]
                .as_ref()
                .map_or(&[][..], |v| &v[..])
                .iter()
                .map(|v| m.transform_point(v))
                .collect();
            for c in &solution.surfaces {
                out.push(signed_distance(&placed, &Point2::new(c[k][0], c[k][1])));
            }
            let depth = surface
                .iter()
                .map(|q| -signed_distance(&placed, q))
                .fold(0.0_f64, f64::max);
            out.push(depth);
        }
        out
    };
    let values = crate::stats::sample_blocks(samples, BLOCK, threads, stop, run);
    let stride = steps * (n_c + 1);
    let done_samples = values.len() / stride;
    let tol = p.tolerance * size;
    let keeps = |s: usize, k: usize| {
        let row = &values[s * stride + k * (n_c + 1)..s * stride + (k + 1) * (n_c + 1)];
        row[..n_c].iter().all(|g| *g <= tol) && row[n_c] <= tol
    };
    let empty = Quantiles {
        min: 0.0,
        p05: 0.0,
        p25: 0.0,
        median: 0.0,
        p75: 0.0,
        p95: 0.0,
        max: 0.0,
    };
    let report_steps = (0..steps)
        .map(|k| {
            let mut gaps: Vec<f64> = (0..done_samples)
                .flat_map(|s| {
                    let base = s * stride + k * (n_c + 1);
                    values[base..base + n_c].iter().map(|g| g.max(0.0))
                })
                .collect();
            let mut depth: Vec<f64> = (0..done_samples)
                .map(|s| values[s * stride + k * (n_c + 1) + n_c])
                .collect();
            StepRobustness {
                gap: Quantiles::of(&mut gaps).unwrap_or(empty),
                penetration: Quantiles::of(&mut depth).unwrap_or(empty),
                in_contact: SuccessRate::new(
                    (0..done_samples).filter(|&s| keeps(s, k)).count(),
                    done_samples,
                ),
            }
        })
        .collect();
    let all = (0..done_samples)
        .filter(|&s| (0..steps).all(|k| keeps(s, k)))
        .count();
    Ok(ContactRobustnessReport {
        kind: "contact-robustness".to_owned(),
        requested: samples,
        samples: done_samples,
        seed,
        stopped: done_samples < samples,
        perturbation: *p,
        size,
        all_steps: SuccessRate::new(all, done_samples),
        steps: report_steps,
    })
}

fn sample_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&(index as u64).to_le_bytes());
    bytes[16..24].copy_from_slice(b"effoptCr");
    ChaCha8Rng::from_seed(bytes)
}
