//! The sparse path of `ffi/ldl` (multifrontal, delayed pivots, the order from the values) on
//! matrices sent to it whatever their size: inertia of scattered blocks and of KKT matrices,
//! and the order that pairs zero-diagonal rows keeping the delays bounded on Ipopt-shaped
//! augmented systems.

mod ldl_support;

use hsl::ma27::{with_dense_max, with_matching, with_nemin, with_null_pivot};
use hsl::Int;
use ldl_support::*;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The sparse path: a block-diagonal matrix of random blocks of known inertia, in a random
    /// order (so fronts, supernodes and delays vary).
    #[test]
    fn sparse_path_inertia_of_scattered_blocks(
        sizes in proptest::collection::vec(1usize..6, 1..10), seed in any::<u64>()
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n: usize = sizes.iter().sum();
        let mut m = vec![vec![0.0; n]; n];
        let (mut at, mut neg) = (0, 0);
        for &k in &sizes {
            let eig: Vec<f64> = (0..k)
                .map(|_| if rng.random_range(0.0..1.0) < 0.5 { neg += 1; -1.0 } else { 1.0 }
                    * rng.random_range(0.1..10.0))
                .collect();
            let b = random_symmetric(&eig, &mut rng);
            for i in 0..k {
                for j in 0..k {
                    m[at + i][at + j] = b[i][j];
                }
            }
            at += k;
        }
        let m = permuted(&m, &shuffled(n, &mut rng));
        let (flag, negative, res) = sparse_solve(&m, &mut rng);
        prop_assert_eq!(flag, 0);
        prop_assert_eq!(negative as usize, neg);
        prop_assert!(res < 1e-10, "residual {}", res);
    }

    /// The sparse path on KKT matrices [H Jᵀ; J 0] (H tridiagonal, diagonally dominant; J
    /// sparse of full row rank) in a random order: exactly m negative eigenvalues, though the
    /// zero diagonal forces delayed and 2 × 2 pivots.
    #[test]
    fn sparse_path_inertia_of_kkt_matrices(
        nx in 2usize..40, frac in 0.1f64..1.0, seed in any::<u64>()
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mc = ((nx as f64 * frac) as usize).clamp(1, nx);
        let n = nx + mc;
        let mut k = vec![vec![0.0; n]; n];
        for i in 0..nx {
            k[i][i] = 3.0 + rng.random_range(0.0..1.0);
            if i + 1 < nx {
                let v = rng.random_range(-1.0..1.0);
                k[i][i + 1] = v;
                k[i + 1][i] = v;
            }
        }
        // Row r of J has its own column cols[r] (full row rank) and maybe entries in columns
        // no row owns.
        let cols = shuffled(nx, &mut rng);
        for r in 0..mc {
            let v = rng.random_range(0.5..2.0);
            k[nx + r][cols[r]] = v;
            k[cols[r]][nx + r] = v;
            for &c in &cols[mc..] {
                if rng.random_range(0.0..1.0) < 0.2 {
                    let v = rng.random_range(-1.0..1.0);
                    k[nx + r][c] = v;
                    k[c][nx + r] = v;
                }
            }
        }
        let k = permuted(&k, &shuffled(n, &mut rng));
        let (flag, negative, res) = sparse_solve(&k, &mut rng);
        prop_assert_eq!(flag, 0);
        prop_assert_eq!(negative as usize, mc);
        prop_assert!(res < 1e-9, "residual {}", res);
    }
}

/// Ipopt's augmented system in its own block order (x, s, c, d):
/// `[W 0 Jcᵀ Jdᵀ; 0 Σs 0 -I; Jc 0 -δ 0; Jd -I 0 -δ]` with `W` (tridiagonal, diagonally dominant,
/// diagonal from `10^w_lo` to `10^w_hi`) and `Σs` positive definite, `Jc`, `Jd` sparse of full row rank
/// (each row owns a column of x) and `δ` the constraint rows' diagonal (0 unless Ipopt
/// regularizes). Its inertia is `nx + md` positive, `mc + md` negative.
fn ipopt_kkt(
    nx: usize,
    mc: usize,
    md: usize,
    (w_lo, w_hi, delta): (f64, f64, f64),
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<f64>> {
    let n = nx + md + mc + md;
    let mut k = vec![vec![0.0; n]; n];
    let set = |k: &mut Vec<Vec<f64>>, i: usize, j: usize, v: f64| {
        k[i][j] = v;
        k[j][i] = v;
    };
    for i in 0..nx {
        set(&mut k, i, i, 10f64.powf(rng.random_range(w_lo..w_hi)));
        if i + 1 < nx {
            let v = rng.random_range(-1.0..1.0) * 1e-4;
            set(&mut k, i, i + 1, v);
        }
    }
    for s in 0..md {
        set(
            &mut k,
            nx + s,
            nx + s,
            10f64.powf(rng.random_range(-2.0..2.0)),
        );
    }
    let cols = shuffled(nx, rng);
    for (r, &own) in cols.iter().enumerate().take(mc + md) {
        let row = nx + md + r;
        set(&mut k, row, row, -delta);
        set(&mut k, row, own, rng.random_range(0.5..2.0));
        for _ in 0..3 {
            let c = rng.random_range(0..nx);
            if c != own {
                set(&mut k, row, c, rng.random_range(-1.0..1.0));
            }
        }
        if r >= mc {
            set(&mut k, row, nx + (r - mc), -1.0);
        }
    }
    k
}

/// Factorizes on the sparse path with the order from the values on or off: the flag, the
/// negative eigenvalues, the delayed pivots (INFO(16)) and the solve's residual.
fn kkt_factor(m: &[Vec<f64>], matching: bool, rng: &mut ChaCha8Rng) -> (Int, Int, Int, f64) {
    with_dense_max(0, || {
        with_matching(matching, || {
            let t = Triplets::lower_of(m);
            let mut s = Ma27::analyse(&t, 1.0);
            let flag = s.factor(&t);
            assert_eq!(
                s.ikeep[2 * t.n],
                2,
                "the order is final after a factorization"
            );
            let b: Vec<f64> = (0..t.n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut x = b.clone();
            assert_eq!(s.solve(t.n, &mut x), 0);
            (flag, s.info[14], s.info[15], residual(m, &x, &b))
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Ipopt-shaped KKT matrices with a zero constraint block: the order from the values keeps
    /// the exact inertia and an accurate solve, and delays fewer pivots than there are rows.
    #[test]
    fn matched_order_on_ipopt_kkt_matrices(
        nx in 10usize..60, frac_c in 0.0f64..0.5, frac_d in 0.0f64..0.5, seed in any::<u64>()
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mc, md) = ((nx as f64 * frac_c) as usize, (nx as f64 * frac_d) as usize);
        let k = ipopt_kkt(nx, mc, md, (-3.0, 1.0, 0.0), &mut rng);
        let n = k.len();
        let (flag, negative, delayed, res) = kkt_factor(&k, true, &mut rng);
        prop_assert_eq!(flag, 0);
        prop_assert_eq!(negative as usize, mc + md);
        prop_assert!(res < 1e-8, "residual {}", res);
        // A pivot is counted once per front it is delayed from: a cascade up the tree gives
        // more delays than rows. A constraint row whose neighbours were all matched elsewhere
        // waits for them (measured: up to about a third of the rows on these small matrices).
        prop_assert!((delayed as usize) < n, "{} delays for {} rows", delayed, n);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Ipopt's inertia-corrected KKT matrices: variable diagonals from 1e9 to 1e21, constraint
    /// rows -1e-9. Unscaled, the threshold tests rejected the constraint rows' pivots in every
    /// front below the root; scaled (sparse::scaling), the pattern's order keeps the exact
    /// inertia, an accurate solve, and fewer delays than rows (no cascade).
    #[test]
    fn badly_scaled_ipopt_kkt_matrices_delay_few_pivots(
        nx in 10usize..60, frac_c in 0.1f64..0.5, frac_d in 0.0f64..0.5, seed in any::<u64>()
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mc, md) = ((nx as f64 * frac_c) as usize, (nx as f64 * frac_d) as usize);
        let k = ipopt_kkt(nx, mc, md, (9.0, 21.0, 1e-9), &mut rng);
        let n = k.len();
        let (flag, negative, delayed, res) = kkt_factor(&k, false, &mut rng);
        prop_assert_eq!(flag, 0);
        prop_assert_eq!(negative as usize, mc + md);
        prop_assert!(res < 1e-8, "residual {}", res);
        prop_assert!((delayed as usize) < n, "{} delays for {} rows", delayed, n);
    }
}

/// The order from the values is computed at the first factorization, marked final in
/// IKEEP(1,3), and kept when the same structure is factorized again with other values.
#[test]
fn order_from_the_values_is_kept_across_factorizations() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let k1 = ipopt_kkt(30, 10, 8, (-3.0, 1.0, 0.0), &mut rng);
    let mut k2 = k1.clone();
    for (i, row) in k2.iter_mut().enumerate().take(30) {
        row[i] += 5.0;
    }
    with_dense_max(0, || {
        with_matching(true, || {
            let t1 = Triplets::lower_of(&k1);
            let t2 = Triplets::lower_of(&k2);
            assert_eq!(
                (t1.irn.clone(), t1.icn.clone()),
                (t2.irn.clone(), t2.icn.clone())
            );
            let mut s = Ma27::analyse(&t1, 1.0);
            assert_eq!(s.ikeep[2 * t1.n], 1, "the pattern's order, to be replaced");
            let pattern_order = s.ikeep[..t1.n].to_vec();
            assert_eq!(s.factor(&t1), 0);
            assert_eq!(s.ikeep[2 * t1.n], 2, "the order from the values, final");
            assert_eq!(s.info[14], 18);
            let kept = s.ikeep.clone();
            assert_ne!(kept[..t1.n], pattern_order[..], "the order was recomputed");
            assert_eq!(s.factor(&t2), 0);
            assert_eq!(s.ikeep, kept, "the second factorization keeps the order");
            assert_eq!(s.info[14], 18);
            let b: Vec<f64> = (0..t2.n).map(|i| i as f64 - 20.0).collect();
            let mut x = b.clone();
            assert_eq!(s.solve(t2.n, &mut x), 0);
            assert!(residual(&k2, &x, &b) < 1e-10);
        })
    });
}

/// Factorizes `m` on the sparse path (pattern order) with the amalgamation parameter `nemin`:
/// the flag, negative eigenvalues, supernodes (starts in IKEEP(:,3)) and the solution of `b`.
fn factor_with_nemin(m: &[Vec<f64>], nemin: usize, b: &[f64]) -> (Int, Int, usize, Vec<f64>) {
    with_dense_max(0, || {
        with_matching(false, || {
            with_nemin(nemin, || {
                let t = Triplets::lower_of(m);
                let mut s = Ma27::analyse(&t, 1.0);
                let supernodes = s.ikeep[2 * t.n + 1..].iter().filter(|&&v| v == 1).count() + 1;
                let flag = s.factor(&t);
                let mut x = b.to_vec();
                assert_eq!(s.solve(t.n, &mut x), 0);
                (flag, s.info[14], supernodes, x)
            })
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Amalgamated supernodes (sparse::NEMIN) factorize Ipopt-shaped KKT matrices, regular and
    /// inertia-corrected, to the same inertia and the same solution as the fundamental ones
    /// (`nemin = 1`), in fewer fronts.
    #[test]
    fn amalgamated_supernodes_agree_with_fundamental_ones(
        nx in 10usize..60, frac_c in 0.1f64..0.5, frac_d in 0.0f64..0.5, corrected in any::<bool>(),
        seed in any::<u64>()
    ) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (mc, md) = ((nx as f64 * frac_c) as usize, (nx as f64 * frac_d) as usize);
        let scales = if corrected { (9.0, 21.0, 1e-9) } else { (-3.0, 1.0, 0.0) };
        let k = ipopt_kkt(nx, mc, md, scales, &mut rng);
        let b: Vec<f64> = (0..k.len()).map(|_| rng.random_range(-1.0..1.0)).collect();
        let (flag1, neg1, fronts1, x1) = factor_with_nemin(&k, 1, &b);
        let (flag, neg, fronts, x) = factor_with_nemin(&k, hsl::sparse::NEMIN, &b);
        prop_assert_eq!((flag1, flag), (0, 0));
        prop_assert_eq!(neg1 as usize, mc + md);
        prop_assert_eq!(neg as usize, mc + md);
        prop_assert!(fronts < fronts1, "{} fronts amalgamated, {} fundamental", fronts, fronts1);
        prop_assert!(residual(&k, &x, &b) < 1e-8, "residual {}", residual(&k, &x, &b));
        let size = x1.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
        let diff = x.iter().zip(&x1).fold(0.0_f64, |a, (p, q)| a.max((p - q).abs()));
        prop_assert!(diff <= 1e-6 * size, "solutions differ by {}", diff);
    }
}

/// The null-pivot tolerance of the sparse path (`EFFOPT_LDL_NULL_PIVOT`): a KKT matrix
/// `[I Jᵀ; J 0]` whose two rows of `J` differ by `1e-13` is factorized by MA27's own rule
/// (tolerance 0) with its tiny pivot counted in the inertia, whatever its sign; with a tolerance of `1e-10` the
/// same matrix is reported rank deficient (`INFO(1) = 3`, rank `n - 1`), while a well
/// conditioned one (rows differing by 1) is not.
#[test]
fn null_pivot_tolerance_reports_nearly_dependent_rows() {
    let kkt = |gap: f64| {
        vec![
            vec![1.0, 0.0, 0.0, 1.0, 1.0],
            vec![0.0, 1.0, 0.0, 1.0, 1.0 + gap],
            vec![0.0, 0.0, 1.0, 1.0, 1.0],
            vec![1.0, 1.0, 1.0, 0.0, 0.0],
            vec![1.0, 1.0 + gap, 1.0, 0.0, 0.0],
        ]
    };
    let factor = |k: &[Vec<f64>]| {
        let t = Triplets::lower_of(k);
        let mut s = Ma27::analyse(&t, 5.0);
        let flag = s.factor(&t);
        (flag, s.info[1], s.info[14])
    };
    with_dense_max(0, || {
        let near = kkt(1e-13);
        // Exactly, the inertia is (3, 2, 0); computed, the tiny pivot's sign is the
        // rounding's (here it comes out positive: one negative eigenvalue counted).
        let (flag, _, negative) = factor(&near);
        assert_eq!(flag, 0, "tolerance 0");
        assert!((1..=2).contains(&negative), "tolerance 0: {negative}");
        with_null_pivot(1e-10, || {
            let (flag, rank, _) = factor(&near);
            assert_eq!((flag, rank), (3, 4), "tolerance 1e-10");
            let (flag, _, negative) = factor(&kkt(1.0));
            assert_eq!(
                (flag, negative),
                (0, 2),
                "well conditioned, tolerance 1e-10"
            );
        });
    });
}

/// `stubborn` rows whose pivots stay just below the threshold in every front of a chain
/// (diagonal `-2e-6` against an entry 1 to the chain's last position; an entry `1e-9` to its
/// first, too small to change them, makes the chain their path to the root; the fill they
/// bring keeps each chain position a supernode of its own), factorized at `u = 1e-4` with
/// fundamental supernodes: the delays, the negative eigenvalues and the solve's residual.
fn chain_of_delays(stubborn: usize) -> (usize, usize, f64) {
    use hsl::sparse::{analyse, factorize, solve, Columns};
    let chain = 40;
    let len = stubborn + chain;
    let last = len - 1;
    let mut m = vec![vec![0.0; len]; len];
    let set = |m: &mut Vec<Vec<f64>>, i: usize, j: usize, v: f64| {
        m[i][j] = v;
        m[j][i] = v;
    };
    for r in 0..stubborn {
        set(&mut m, r, r, -2e-6);
        set(&mut m, r, stubborn, 1e-9);
        set(&mut m, r, last, 1.0);
    }
    for k in stubborn..len {
        set(&mut m, k, k, 4.0 + k as f64 * 0.01);
        if k < last {
            set(&mut m, k, k + 1, 1.0);
        }
    }
    let entries: Vec<(usize, usize, f64)> = (0..len)
        .flat_map(|i| (0..=i).map(move |j| (i, j)))
        .filter(|&(i, j)| m[i][j] != 0.0)
        .map(|(i, j)| (i, j, m[i][j]))
        .collect();
    let adj: Vec<Vec<usize>> = (0..len)
        .map(|i| (0..len).filter(|&j| j != i && m[i][j] != 0.0).collect())
        .collect();
    let an = analyse(&adj, &[], 1);
    let cols = Columns::new(len, entries.iter().copied());
    let var_of: Vec<usize> = (0..len).collect();
    let (factors, inertia) = factorize(&cols, &an, &var_of, 1e-4, 0.0, 0.0).unwrap();
    let b: Vec<f64> = (0..len).map(|i| (i as f64 * 0.7).sin()).collect();
    let mut x = b.clone();
    solve(&factors.ints, &factors.reals, &mut x).unwrap();
    (inertia.delayed, inertia.negative, residual(&m, &x, &b))
}

/// Rows whose pivots stay just below the threshold are not passed up every front to the
/// root: once a front carries `RELAX_FRONT_DELAYS` of them each earlier delay divides their
/// threshold by `RELAX_PER_DELAY`, so each is eliminated after at most
/// `1 + log(u / 2e-6) / log(RELAX_PER_DELAY)` delays (3 at `u = 1e-4`), not the 40 fronts of
/// the chain. Fewer of them are tested at `u` for their first `FREE_DELAYS` delays (MA27's
/// rule), then relaxed the same way. The inertia and the solve stay exact either way.
#[test]
fn rows_below_the_threshold_are_delayed_a_bounded_number_of_times() {
    use hsl::sparse::{FREE_DELAYS, RELAX_FRONT_DELAYS, RELAX_PER_DELAY};
    let many = RELAX_FRONT_DELAYS + 20;
    let per_row = 1 + ((1e-4_f64 / 2e-6).ln() / RELAX_PER_DELAY.ln()).ceil() as usize;
    assert!(
        per_row <= 4,
        "RELAX_PER_DELAY {RELAX_PER_DELAY} relaxes too little"
    );
    let (delayed, negative, res) = chain_of_delays(many);
    assert!(delayed >= many, "the first test at u fails for each row");
    assert!(
        delayed <= many * per_row,
        "{delayed} delays for {many} rows"
    );
    assert_eq!(negative, many);
    assert!(res < 1e-9, "residual {res}");
    // Below the trigger: the first FREE_DELAYS tests at u, then the same relaxation.
    let few = 10;
    let free = usize::from(FREE_DELAYS);
    let (delayed, negative, res) = chain_of_delays(few);
    assert!(delayed > few * free, "{delayed} delays for {few} rows");
    assert!(
        delayed <= few * (free + per_row),
        "{delayed} delays for {few} rows"
    );
    assert_eq!(negative, few);
    assert!(res < 1e-9, "residual {res}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// `Columns::fill_pattern` and its slots lay out the columns `Columns::fill` lays out:
    /// entries of either triangle, duplicates kept, in any order.
    #[test]
    fn pattern_slots_give_the_filled_columns(
        n in 1usize..40, picks in proptest::collection::vec((0usize..40, 0usize..40, -5.0f64..5.0), 0..200)
    ) {
        use hsl::sparse::Columns;
        let entries: Vec<(usize, usize, f64)> =
            picks.iter().map(|&(i, j, v)| (i % n, j % n, v)).collect();
        let filled = Columns::new(n, entries.iter().copied());
        let (mut laid, mut slot) = (Columns::default(), Vec::new());
        laid.fill_pattern(n, entries.iter().map(|&(i, j, _)| (i, j)), &mut slot);
        prop_assert_eq!(slot.len(), entries.len());
        for (&at, &(_, _, v)) in slot.iter().zip(&entries) {
            laid.value[at] = v;
        }
        prop_assert_eq!(&laid.start, &filled.start);
        prop_assert_eq!(&laid.row, &filled.row);
        prop_assert_eq!(
            laid.value.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            filled.value.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
}
