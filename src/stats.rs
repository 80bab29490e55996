//! Small statistics shared by the Monte Carlo estimates of `grasp::robustness` and
//! `contact::robustness`: normal draws, the Wilson score interval, quantiles.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A standard normal number (Box-Muller).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    // 1 - U in (0, 1] keeps the logarithm finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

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

/// Runs samples `0..samples` on up to `threads` threads in blocks of `block`, each sample's
/// outputs from `run(sample)`, and returns the outputs of the leading complete blocks in sample
/// order: the same whatever the thread count, since every sample draws from its own seeded
/// stream. `stop` is polled before every sample; a block it interrupts is dropped with every
/// later one, so the result covers `0..n` for some `n <= samples` (a whole number of blocks
/// unless every sample ran).
pub(crate) fn sample_blocks<T: Send>(
    samples: usize,
    block: usize,
    threads: usize,
    stop: &AtomicBool,
    run: impl Fn(usize) -> Vec<T> + Sync,
) -> Vec<T> {
    let block = block.max(1);
    let blocks = samples.div_ceil(block);
    let next = AtomicUsize::new(0);
    let threads = threads.clamp(1, blocks.max(1));
    let done: Vec<Vec<(usize, Vec<T>)>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    'blocks: loop {
                        let b = next.fetch_add(1, Ordering::Relaxed);
                        if b >= blocks {
                            break;
                        }
                        let mut out = Vec::new();
                        for i in b * block..((b + 1) * block).min(samples) {
                            if stop.load(Ordering::Relaxed) {
                                break 'blocks;
                            }
                            out.extend(run(i));
                        }
                        mine.push((b, out));
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_default())
            .collect()
    });
    let mut by_block: Vec<Option<Vec<T>>> = (0..blocks).map(|_| None).collect();
    for (b, out) in done.into_iter().flatten() {
        by_block[b] = Some(out);
    }
    by_block.into_iter().map_while(|b| b).flatten().collect()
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
}
