//! effopt's LDLᵀ (`ffi/ldl`) through MA27's interface as Ipopt calls it: one analysis
//! (`ma27ad_`), then factorizations (`ma27bd_`) of new values of the same pattern and solves
//! (`ma27cd_`), on Ipopt-shaped augmented systems of 2 000 and 10 000 rows (the sparse path):
//! variables with barrier diagonals from 1e-2 to 1e6 and a band of Hessian couplings,
//! constraint rows of four Jacobian entries each among six neighbouring variables and a zero
//! diagonal. Seconds per
//! factorization and per solve.
//!
//! Run: `cargo bench --bench ldl`. Results: docs/benchmarks.md ("LDL shim").

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;

#[path = "../tests/ldl_support/mod.rs"]
mod ldl_support;
use ldl_support::{Ma27, Triplets};

/// The lower triangle of `[H + D, Jᵀ; J, 0]` with `nx` variables and `m` constraint rows (1-based
/// triplets, the constraint rows' zero diagonals included as Ipopt passes them).
fn kkt(nx: usize, m: usize, rng: &mut ChaCha8Rng) -> Triplets {
    let n = nx + m;
    let (mut irn, mut icn, mut val) = (Vec::new(), Vec::new(), Vec::new());
    let mut push = |i: usize, j: usize, v: f64| {
        irn.push(i as i32 + 1);
        icn.push(j as i32 + 1);
        val.push(v);
    };
    for i in 0..nx {
        push(i, i, 10f64.powf(rng.random_range(-2.0..6.0)));
        if i + 1 < nx {
            push(i + 1, i, rng.random_range(-1.0..1.0));
        }
    }
    for r in 0..m {
        push(nx + r, nx + r, 0.0);
        // Local couplings, as a contact row couples the poses of neighbouring steps.
        let at = r * nx / m;
        for _ in 0..4 {
            let j = (at + rng.random_range(0..6)).min(nx - 1);
            push(nx + r, j, rng.random_range(-1.0..1.0));
        }
    }
    Triplets { n, irn, icn, val }
}

/// `t` with new values on the same pattern (the variables' diagonals redrawn), as at Ipopt's
/// next iteration.
fn next_values(t: &Triplets, nx: usize, rng: &mut ChaCha8Rng) -> Triplets {
    let val = t
        .irn
        .iter()
        .zip(&t.icn)
        .zip(&t.val)
        .map(|((&i, &j), &v)| {
            if i == j && (i as usize) <= nx {
                10f64.powf(rng.random_range(-2.0..6.0))
            } else {
                v
            }
        })
        .collect();
    Triplets {
        n: t.n,
        irn: t.irn.clone(),
        icn: t.icn.clone(),
        val,
    }
}

fn bench(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("ldl_ma27");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    for (nx, m) in [(600usize, 1400usize), (3000, 7000)] {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let t = kkt(nx, m, &mut rng);
        let values: Vec<Triplets> = (0..4).map(|_| next_values(&t, nx, &mut rng)).collect();
        let mut s = Ma27::analyse(&t, 2.0);
        // Ipopt's effopt setting of ma27_pivtol.
        s.cntl[0] = 1e-4;
        assert!(s.factor(&t) >= 0, "INFO(1) = {}", s.info[0]);
        let n = t.n;
        g.bench_with_input(BenchmarkId::new("factorize", n), &n, |b, _| {
            let mut k = 0;
            b.iter(|| {
                k = (k + 1) % values.len();
                black_box(s.factor(&values[k]))
            })
        });
        let rhs: Vec<f64> = (0..n).map(|i| 1.0 + (i % 7) as f64).collect();
        g.bench_with_input(BenchmarkId::new("solve", n), &n, |b, _| {
            b.iter(|| {
                let mut x = rhs.clone();
                black_box(s.solve(n, &mut x))
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
