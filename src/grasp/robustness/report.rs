//! The robustness report (`robustness.json`): success probabilities with 95% Wilson
//! intervals, quality quantiles and histogram, failure modes, and where the failing samples
//! first touched each object.

use serde::{Deserialize, Serialize};

use super::sample::ObjectOutcome;
use super::{FailureMode, Perturbation, Tolerances};
use crate::grasp::solution::GripperSolution;

/// The most failing first-touch points kept per object (for the figure).
pub const MAX_FAILING_TOUCHES: usize = 2000;

/// Bins of the quality histogram.
pub const HISTOGRAM_BINS: usize = 20;

/// A success count and its probability with the 95% Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SuccessRate {
    /// Successful samples.
    pub successes: usize,
    /// Samples.
    pub samples: usize,
    /// `successes / samples`.
    pub probability: f64,
    /// The 95% Wilson score interval `[lo, hi]` of the probability.
    pub wilson95: [f64; 2],
}

impl SuccessRate {
    /// The rate of `successes` in `samples` (`samples > 0`).
    pub fn new(successes: usize, samples: usize) -> Self {
        let n = samples.max(1) as f64;
        let p = successes as f64 / n;
        Self {
            successes,
            samples,
            probability: p,
            wilson95: wilson(successes, samples, 1.959_963_984_540_054),
        }
    }
}

/// The Wilson score interval for `k` successes in `n` trials at normal quantile `z`:
/// `(p + z^2/2n -+ z sqrt(p(1-p)/n + z^2/4n^2)) / (1 + z^2/n)`.
pub fn wilson(k: usize, n: usize, z: f64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let n = n as f64;
    let p = k as f64 / n;
    let z2 = z * z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Quantiles of a distribution (linear interpolation between order statistics).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// Smallest.
    pub min: f64,
    /// 5%.
    pub p05: f64,
    /// 25%.
    pub p25: f64,
    /// Median.
    pub median: f64,
    /// 75%.
    pub p75: f64,
    /// 95%.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

impl Quantiles {
    /// The quantiles of `values` (`None` when empty); sorts them.
    pub fn of(values: &mut [f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let x = p * (values.len() - 1) as f64;
            let (i, f) = (x.floor() as usize, x - x.floor());
            let j = (i + 1).min(values.len() - 1);
            values[i] * (1.0 - f) + values[j] * f
        };
        Some(Self {
            min: values[0],
            p05: q(0.05),
            p25: q(0.25),
            median: q(0.5),
            p75: q(0.75),
            p95: q(0.95),
            max: values[values.len() - 1],
        })
    }
}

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
    fn wilson_matches_the_textbook_values() {
        // 8 of 10 at z = 1.96: [0.490, 0.943].
        let [lo, hi] = wilson(8, 10, 1.96);
        assert!(
            (lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3,
            "{lo} {hi}"
        );
        let [lo, hi] = wilson(10, 10, 1.96);
        assert!(hi == 1.0 && (lo - 0.7225).abs() < 1e-3);
    }

    #[test]
    fn quantiles_interpolate() {
        let mut v: Vec<f64> = (0..=100).rev().map(f64::from).collect();
        let q = Quantiles::of(&mut v).unwrap();
        assert_eq!((q.min, q.p05, q.median, q.max), (0.0, 5.0, 50.0, 100.0));
    }

    #[test]
    fn histogram_counts_every_value() {
        let v: Vec<f64> = (0..50).map(f64::from).collect();
        let h = Histogram::of_sorted(&v, 5);
        assert_eq!(h.counts, vec![10; 5]);
        assert_eq!(h.edges.len(), 6);
    }
}
