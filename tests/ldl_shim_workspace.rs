//! The sparse path's workspace kept between factorizations (`hsl::sparse::Workspace`, and the
//! thread's own behind `ma27bd_`): a sequence of factorizations of matrices of different sizes
//! and orders through one workspace gives, bit for bit, the factors and inertia that a fresh
//! workspace gives for each, also after a factorization the stop hook interrupted.

mod ldl_support;

use std::os::raw::{c_int, c_void};
use std::sync::atomic::{AtomicUsize, Ordering};

use hsl::ma27::{with_dense_max, with_matching};
use hsl::sparse::{analyse, factorize, factorize_in, Columns, Factors, Inertia, Workspace};
use hsl::Int;
use ldl_support::*;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random sparse symmetric indefinite matrix of order `n`: about three off-diagonal entries
/// per row and a diagonal that is zero on a third of the rows and small on another third (so
/// that pivots fail the threshold test and are delayed).
fn random_sparse(n: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut m = vec![vec![0.0; n]; n];
    for i in 0..n {
        let d = match rng.random_range(0..3) {
            0 => 0.0,
            1 => rng.random_range(-1.0..1.0) * 1e-6,
            _ => rng.random_range(-2.0..2.0),
        };
        let set = |m: &mut Vec<Vec<f64>>, j: usize, v: f64| {
            m[i][j] = v;
            m[j][i] = v;
        };
        set(&mut m, i, d);
        for _ in 0..3 {
            let j = rng.random_range(0..n);
            if j != i {
                set(&mut m, j, rng.random_range(-1.0..1.0));
            }
        }
    }
    m
}

/// What one factorization needs: the ordered lower triangle, its analysis and the variables.
struct Problem {
    cols: Columns,
    an: hsl::sparse::Analysis,
    var_of: Vec<usize>,
}

/// `m` in the order `order` (`order[v]` the position of variable `v`), analysed with `nemin`.
fn problem(m: &[Vec<f64>], order: &[usize], nemin: usize) -> Problem {
    let n = m.len();
    let mut entries = Vec::new();
    let mut adj = vec![Vec::new(); n];
    for i in 0..n {
        for j in 0..=i {
            if m[i][j] != 0.0 || i == j {
                entries.push((order[i], order[j], m[i][j]));
                if i != j {
                    adj[order[i]].push(order[j]);
                    adj[order[j]].push(order[i]);
                }
            }
        }
    }
    let mut var_of = vec![0; n];
    for (v, &p) in order.iter().enumerate() {
        var_of[p] = v;
    }
    Problem {
        cols: Columns::new(n, entries.into_iter()),
        an: analyse(&adj, &[], nemin),
        var_of,
    }
}

/// The factors' reals as bits (so that equality is bit for bit).
fn bits(f: &Factors) -> Vec<u64> {
    f.reals.iter().map(|v| v.to_bits()).collect()
}

const U: f64 = 1e-4;

fn fresh(p: &Problem) -> (Factors, Inertia) {
    factorize(&p.cols, &p.an, &p.var_of, U, 0.0, 1e-12).unwrap()
}

fn reused(ws: &mut Workspace, p: &Problem) -> Inertia {
    factorize_in(ws, &p.cols, &p.an, &p.var_of, U, 0.0, 1e-12).unwrap()
}

/// Random problems of the sizes given, in random orders (whose elimination trees are not
/// postordered, so freed contribution blocks sit below live ones) or in the natural one.
fn problems(sizes: &[usize], seed: u64) -> Vec<Problem> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    sizes
        .iter()
        .map(|&n| {
            let m = random_sparse(n, &mut rng);
            let order = if rng.random_range(0..2) == 0 {
                shuffled(n, &mut rng)
            } else {
                (0..n).collect()
            };
            problem(&m, &order, [1, 4, 16][rng.random_range(0..3)])
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// One workspace through a sequence of factorizations of different sizes: each gives the
    /// factors (bit for bit) and inertia of a fresh workspace.
    #[test]
    fn reused_workspace_gives_the_fresh_factors(
        sizes in proptest::collection::vec(2usize..90, 1..7), seed in any::<u64>()
    ) {
        let mut ws = Workspace::new();
        for p in &problems(&sizes, seed) {
            let (factors, inertia) = fresh(p);
            prop_assert_eq!(reused(&mut ws, p), inertia);
            prop_assert_eq!(&ws.factors().ints, &factors.ints);
            prop_assert_eq!(bits(ws.factors()), bits(&factors));
        }
    }
}

/// The sequences above do delay pivots (the contribution stack carries delayed rows), and a
/// workspace that factorized a large matrix then a small one keeps its space and gives the
/// fresh factors of both.
#[test]
fn large_then_small_then_large() {
    let ps = problems(&[300, 12, 300, 57], 7);
    let mut ws = Workspace::new();
    let mut delayed = 0;
    let mut held = Vec::new();
    for p in &ps {
        let (factors, inertia) = fresh(p);
        assert_eq!(reused(&mut ws, p), inertia);
        assert_eq!(ws.factors().ints, factors.ints);
        assert_eq!(bits(ws.factors()), bits(&factors));
        delayed += inertia.delayed;
        held.push(ws.reals_held());
    }
    assert!(delayed > 0, "no pivot was delayed");
    // Grown, never shrunk: the small matrix's factorization kept the large one's space.
    assert!(held.windows(2).all(|w| w[1] >= w[0]), "{held:?}");
}

unsafe extern "C" fn after_count(data: *mut c_void) -> c_int {
    // SAFETY: the test passes a pointer to an AtomicUsize that outlives the hook.
    let left = unsafe { &*(data as *const AtomicUsize) };
    c_int::from(left.fetch_sub(1, Ordering::SeqCst) <= 1)
}

/// A factorization the stop hook interrupted halfway leaves the workspace in some state (rows
/// marked in the front, blocks on the stack): the next one through it still gives the fresh
/// factors.
#[test]
fn factorization_after_a_stop_gives_the_fresh_factors() {
    let ps = problems(&[200, 150], 11);
    let mut ws = Workspace::new();
    let left = AtomicUsize::new(60);
    // SAFETY: `left` outlives the hook, which is cleared below before it goes.
    unsafe { hsl::stop::effopt_ldl_set_stop(Some(after_count), &left as *const _ as *mut c_void) };
    let stopped = factorize_in(&mut ws, &ps[0].cols, &ps[0].an, &ps[0].var_of, U, 0.0, 0.0);
    // SAFETY: clearing the hook.
    unsafe { hsl::stop::effopt_ldl_set_stop(None, std::ptr::null_mut()) };
    assert!(stopped.is_err(), "the hook did not stop the factorization");
    for p in ps.iter().rev() {
        let (factors, inertia) = fresh(p);
        assert_eq!(reused(&mut ws, p), inertia);
        assert_eq!(ws.factors().ints, factors.ints);
        assert_eq!(bits(ws.factors()), bits(&factors));
    }
}

/// What `ma27bd_` leaves in `IW`, `A` and `INFO` for each matrix of `ms` in turn (each its own
/// analysis), on the sparse path.
fn shim_sequence(ms: &[Vec<Vec<f64>>]) -> Vec<(Vec<Int>, Vec<u64>, [Int; 20])> {
    with_dense_max(0, || {
        with_matching(false, || {
            ms.iter()
                .map(|m| {
                    let t = Triplets::lower_of(m);
                    let mut s = Ma27::analyse(&t, 1.0);
                    s.factor(&t);
                    let a = s.a.iter().map(|v| v.to_bits()).collect();
                    (s.iw.clone(), a, s.info)
                })
                .collect()
        })
    })
}

/// Through `ma27bd_`: the matrices factorized in turn on one thread (whose workspace is kept
/// between the calls) leave the arrays each leaves when factorized alone on a new thread.
#[test]
fn ma27bd_sequence_matches_fresh_threads() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let ms: Vec<Vec<Vec<f64>>> = [120, 30, 120, 75]
        .iter()
        .map(|&n| random_sparse(n, &mut rng))
        .collect();
    let together = std::thread::scope(|s| s.spawn(|| shim_sequence(&ms)).join().unwrap());
    for (m, got) in ms.iter().zip(&together) {
        let alone = std::thread::scope(|s| {
            s.spawn(|| shim_sequence(std::slice::from_ref(m)))
                .join()
                .unwrap()
        });
        assert_eq!(&alone[0], got);
    }
}

/// `t`'s pattern with each value multiplied by a random factor in `[0.5, 2)`.
fn revalued(t: &Triplets, rng: &mut ChaCha8Rng) -> Triplets {
    Triplets {
        n: t.n,
        irn: t.irn.clone(),
        icn: t.icn.clone(),
        val: t
            .val
            .iter()
            .map(|v| v * rng.random_range(0.5..2.0))
            .collect(),
    }
}

/// What one analysis of `pattern` and a factorization and solve of each of `values` leave:
/// `IW`, `A` (bits), `INFO` and the solution (bits) of a fixed right-hand side.
type Left = (Vec<Int>, Vec<u64>, [Int; 20], Vec<u64>);

fn analyse_then_factor(pattern: &Triplets, values: &[&Triplets]) -> Vec<Left> {
    with_dense_max(0, || {
        with_matching(false, || {
            let mut s = Ma27::analyse(pattern, 1.0);
            values
                .iter()
                .map(|t| {
                    s.factor(t);
                    let mut x: Vec<f64> = (0..t.n).map(|k| 1.0 + k as f64 / 7.0).collect();
                    assert_eq!(s.solve(t.n, &mut x), 0);
                    // The parts written (the arrays may have grown in an earlier call and
                    // hold its data beyond): IW's header and factor stream (its length in
                    // the stream's header), A's values, factors and scale.
                    let (reals, ints) = (s.iw[6] as usize, s.iw[7] as usize);
                    let a = s.a[..t.val.len() + reals + t.n]
                        .iter()
                        .map(|v| v.to_bits())
                        .collect();
                    let x = x.iter().map(|v| v.to_bits()).collect();
                    (s.iw[..5 + ints].to_vec(), a, s.info, x)
                })
                .collect()
        })
    })
}

/// `ma27bd_`'s sparse path keeps the last pattern it converted (entries to variables and
/// columns): on one thread, matrices of one pattern with new values, then another pattern,
/// then the first with an entry out of range (converted afresh, not kept), then the first
/// again, each leave the arrays, `INFO` and solution that a fresh thread leaves for the same
/// analysis and values, bit for bit.
#[test]
fn kept_pattern_gives_the_fresh_arrays() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (m, other) = (random_sparse(150, &mut rng), random_sparse(150, &mut rng));
    let first = Triplets::lower_of(&m);
    let (second, third) = (revalued(&first, &mut rng), revalued(&first, &mut rng));
    let other = Triplets::lower_of(&other);
    let mut outside = revalued(&first, &mut rng);
    outside.irn.push(151);
    outside.icn.push(1);
    outside.val.push(3.0);
    let steps: Vec<(&Triplets, Vec<&Triplets>)> = vec![
        (&first, vec![&first, &second, &third]),
        (&other, vec![&other]),
        (&outside, vec![&outside]),
        (&first, vec![&third, &first]),
    ];
    let together = std::thread::scope(|s| {
        s.spawn(|| {
            steps
                .iter()
                .flat_map(|(p, vs)| analyse_then_factor(p, vs))
                .collect::<Vec<_>>()
        })
        .join()
        .unwrap()
    });
    let alone: Vec<Left> = steps
        .iter()
        .flat_map(|(p, vs)| vs.iter().map(move |v| (*p, *v)))
        .map(|(p, v)| {
            std::thread::scope(|s| s.spawn(|| analyse_then_factor(p, &[v])).join().unwrap())
                .remove(0)
        })
        .collect();
    assert_eq!(together.len(), 7);
    assert_eq!(together, alone);
    // The out-of-range entry was reported (INFO(1) = 1) and the others factorized cleanly.
    assert_eq!(together[4].2[0], 1);
    assert!(together
        .iter()
        .enumerate()
        .all(|(k, l)| k == 4 || l.2[0] == 0));
}
