//! The robustness report (`robustness.json`): success probabilities with 95% Wilson
//! intervals, quality quantiles and histogram, failure modes, and where the failing samples
//! first touched each object.

use serde::{Deserialize, Serialize};

pub use crate::stats::{wilson, Quantiles, SuccessRate};

use super::sample::ObjectOutcome;
use super::{FailureMode, Perturbation, Tolerances};
use crate::grasp::solution::GripperSolution;

/// The most failing first-touch points kept per object (for the figure).
pub const MAX_FAILING_TOUCHES: usize = 500;

/// Bins of the quality histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// Failure modes counted over the samples (module docs of [`super`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct FailureCounts {
    /// A planned contact was not made.
    pub contact_missed: usize,
    /// A planned contact was not made and the jaw touched elsewhere.
    pub wrong_contact: usize,
    /// The grasp QP on the contacts made has no solution.
    pub unstable: usize,
    /// A jaw would hit the object on its way in.
    pub penetration: usize,
}

/// A histogram: `counts[i]` values in `[edges[i], edges[i + 1])` (the last bin closed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Histogram {
    /// Bin edges, one more than the counts.
    pub edges: Vec<f64>,
    /// Counts.
    pub counts: Vec<usize>,
}

impl Histogram {
    /// `bins` equal bins over the range of sorted `values` (empty for no values).
    pub fn of_sorted(values: &[f64], bins: usize) -> Self {
        let (Some(&lo), Some(&hi)) = (values.first(), values.last()) else {
            return Self {
                edges: Vec::new(),
                counts: Vec::new(),
            };
        };
        let width = if hi > lo {
            (hi - lo) / bins as f64
        } else {
            1.0
        };
        let edges = (0..=bins).map(|i| lo + width * i as f64).collect();
        let mut counts = vec![0; bins];
        for v in values {
            let b = (((v - lo) / width) as usize).min(bins - 1);
            counts[b] += 1;
        }
        Self { edges, counts }
    }
}

/// The robustness of one object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectRobustness {
    /// Success over the samples.
    pub success: SuccessRate,
    /// The outcome without any perturbation.
    pub nominal: FailureMode,
    /// The design's own quality of this object (internal units), as written in the solution.
    pub design_quality: Option<f64>,
    /// The quality of the successful samples (internal units); absent when none succeeded.
    pub quality: Option<Quantiles>,
    /// Their histogram.
    pub quality_histogram: Histogram,
    /// The failures by mode.
    pub failures: FailureCounts,
    /// Samples that made contacts beside all the planned ones (not failures).
    pub extra_contacts: usize,
    /// The first touching points of the jaws in failing samples, in the object's frame and
    /// the file's units (at most [`MAX_FAILING_TOUCHES`], the first samples' first).
    pub failing_first_touches: Vec<[f64; 2]>,
}

/// `robustness.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustnessReport {
    /// Always `"grasp-robustness"`.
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
    pub perturbation: Perturbation,
    /// The tolerances.
    pub tolerances: Tolerances,
    /// Samples in which every object succeeded.
    pub all_objects: SuccessRate,
    /// Per object.
    pub objects: Vec<ObjectRobustness>,
}

/// What [`aggregate`] needs beside the outcomes.
#[derive(Debug, Clone, Copy)]
pub struct Header {
    /// Samples asked for.
    pub requested: usize,
    /// Samples done.
    pub samples: usize,
    /// The seed.
    pub seed: u64,
    /// Whether stopped early.
    pub stopped: bool,
    /// The perturbations.
    pub perturbation: Perturbation,
    /// The tolerances.
    pub tolerances: Tolerances,
    /// The characteristic length (internal to file units).
    pub length: f64,
}

/// Builds the report from the outcomes, sample-major (`outcomes[s * objects + k]`).
pub fn aggregate(
    outcomes: &[ObjectOutcome],
    nominal: &[ObjectOutcome],
    design: &GripperSolution,
    objects: usize,
    h: Header,
) -> RobustnessReport {
    let mut reports = Vec::with_capacity(objects);
    for (k, nominal) in nominal.iter().enumerate().take(objects) {
        let mine = outcomes.iter().skip(k).step_by(objects.max(1));
        let mut failures = FailureCounts::default();
        let mut qualities = Vec::new();
        let mut touches = Vec::new();
        let mut extra = 0;
        let mut successes = 0;
        for o in mine {
            extra += usize::from(o.extra_contacts > 0);
            match o.mode {
                FailureMode::Success => {
                    successes += 1;
                    qualities.extend(o.quality);
                }
                m => {
                    match m {
                        FailureMode::ContactMissed => failures.contact_missed += 1,
                        FailureMode::WrongContact => failures.wrong_contact += 1,
                        FailureMode::Unstable => failures.unstable += 1,
                        _ => failures.penetration += 1,
                    }
                    for p in o.first_touch.iter().flatten() {
                        if touches.len() < MAX_FAILING_TOUCHES {
                            touches.push([p[0] * h.length, p[1] * h.length]);
                        }
                    }
                }
            }
        }
        let quality = Quantiles::of(&mut qualities);
        reports.push(ObjectRobustness {
            success: SuccessRate::new(successes, h.samples),
            nominal: nominal.mode,
            design_quality: design.grasps[k].quality,
            quality,
            quality_histogram: Histogram::of_sorted(&qualities, HISTOGRAM_BINS),
            failures,
            extra_contacts: extra,
            failing_first_touches: touches,
        });
    }
    let all = (0..h.samples)
        .filter(|s| {
            outcomes[s * objects..(s + 1) * objects]
                .iter()
                .all(|o| o.mode == FailureMode::Success)
        })
        .count();
    RobustnessReport {
        kind: "grasp-robustness".to_owned(),
        requested: h.requested,
        samples: h.samples,
        seed: h.seed,
        stopped: h.stopped,
        perturbation: h.perturbation,
        tolerances: h.tolerances,
        all_objects: SuccessRate::new(all, h.samples),
        objects: reports,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn histogram_counts_every_value() {
        let v: Vec<f64> = (0..50).map(f64::from).collect();
        let h = Histogram::of_sorted(&v, 5);
        assert_eq!(h.counts, vec![10; 5]);
        assert_eq!(h.edges.len(), 6);
    }
}
