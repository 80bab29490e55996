//! Designing for robustness: a grasp problem's `[robustness]` section expands every object
//! into perturbed copies, solved together by the multi-object design of Sec. 3.5 (the
//! thesis's own suggestion, Sec. 4.2.3: "design an effector for a set of variations of a
//! single object geometry").
//!
//! The expanded problem keeps the original objects first (indices `0..K`), then copy 1 of
//! every object, copy 2, and so on, so a design's first `K` grasps are those of the original
//! objects. Each copy has the original's contacts (edges, jaws, `t` guesses) and pose; its
//! vertices move by independent normal noise of standard deviation `shape` times the object's
//! size (bounding-box diagonal), drawn from a ChaCha8 generator seeded with
//! `(seed, object, copy)` (a copy that is no longer simple is drawn again).
//!
//! Only the shape can be varied this way: every copy gets its own effector pose and opening
//! in the design, so copies at other poses relative to the gripper would be grasped each at
//! its own best pose, which says nothing about a pose error.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::geometry::Polygon;
use crate::grasp::problem::{DesignObject, GraspProblem};
use crate::stats::normal;

/// A validated `[robustness]` section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variations {
    /// Perturbed copies per object (beside the original).
    pub count: usize,
    /// Vertex noise, fraction of the object's size.
    pub shape: f64,
    /// Seed of the copies.
    pub seed: u64,
}

fn copy_rng(seed: u64, object: usize, copy: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&(object as u64).to_le_bytes());
    bytes[16..24].copy_from_slice(&(copy as u64).to_le_bytes());
    bytes[24..32].copy_from_slice(b"effoptVr");
    ChaCha8Rng::from_seed(bytes)
}

/// One perturbed copy of `o`.
fn perturbed(o: &DesignObject, sigma: f64, rng: &mut ChaCha8Rng) -> DesignObject {
    for _ in 0..100 {
        let v: Vec<_> = o
            .object
            .vertices_as_written
            .iter()
            .map(|p| nalgebra::Point2::new(p.x + sigma * normal(rng), p.y + sigma * normal(rng)))
            .collect();
        if let Ok(polygon) = Polygon::new(v.clone()) {
            let mut copy = o.clone();
            copy.object.polygon = polygon;
            copy.object.vertices_as_written = v;
            return copy;
        }
    }
    o.clone()
}

/// The problem with `v.count` perturbed copies of every object after the originals (module
/// docs).
pub fn expand(problem: GraspProblem, v: &Variations) -> GraspProblem {
    let k = problem.objects.len();
    let mut objects = problem.objects.clone();
    objects.reserve(k * v.count);
    for copy in 1..=v.count {
        for (i, o) in problem.objects.iter().enumerate() {
            let (lo, hi) = o.object.polygon.bounds();
            let sigma = v.shape * (hi - lo).norm();
            objects.push(perturbed(o, sigma, &mut copy_rng(v.seed, i, copy)));
        }
    }
    GraspProblem { objects, ..problem }
}
