//! The MA27 interface of `ffi/ldl` (libhsl.so) on its own: inertia of random symmetric
//! indefinite matrices, singular and nearly singular ones, and every error path Ipopt's
//! Ma27TSolverInterface relies on; then the built library loaded the way effopt loads it, and
//! Ipopt solving with both linear solvers to the same answers. The sparse path's own property
//! tests are in tests/ldl_shim_sparse.rs.

mod ldl_support;

use assert_cmd::Command;
use hsl::{ma27ad_, ma27id_, Int};
use ldl_support::*;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// INFO(15) is the number of negative eigenvalues, and the solve is accurate.
    #[test]
    fn inertia_and_solution_of_random_indefinite_matrices(
        pos in 0usize..12, neg in 0usize..12, seed in any::<u64>()
    ) {
        prop_assume!(pos + neg > 0);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let eig: Vec<f64> = (0..pos + neg)
            .map(|i| if i < pos { 1.0 } else { -1.0 } * rng.random_range(0.1..10.0))
            .collect();
        let m = random_symmetric(&eig, &mut rng);
        let t = Triplets::lower_of(&m);
        let mut s = Ma27::analyse(&t, 5.0);
        prop_assert_eq!(s.factor(&t), 0);
        prop_assert_eq!(s.info[14] as usize, neg);
        let b: Vec<f64> = (0..t.n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut x = b.clone();
        prop_assert_eq!(s.solve(t.n, &mut x), 0);
        prop_assert!(residual(&m, &x, &b) < 1e-10, "residual {}", residual(&m, &x, &b));
    }
}

/// A KKT matrix [H Jᵀ; J 0] with H positive definite and J of full row rank has n positive
/// and m negative eigenvalues; its zero diagonal block needs 2 × 2 pivots.
#[test]
fn kkt_matrix_with_zero_block() {
    on_both_paths(kkt_matrix_with_zero_block_on);
}

fn kkt_matrix_with_zero_block_on() {
    let (n, m) = (6, 3);
    let mut k = vec![vec![0.0; n + m]; n + m];
    for i in 0..n {
        k[i][i] = 2.0 + i as f64;
        if i + 1 < n {
            k[i][i + 1] = 0.5;
            k[i + 1][i] = 0.5;
        }
    }
    for r in 0..m {
        for c in [2 * r, 2 * r + 1] {
            k[n + r][c] = 1.0 + c as f64;
            k[c][n + r] = 1.0 + c as f64;
        }
    }
    let t = Triplets::lower_of(&k);
    let mut s = Ma27::analyse(&t, 5.0);
    assert_eq!(s.factor(&t), 0);
    assert_eq!(s.info[14], m as Int);
    let b: Vec<f64> = (0..n + m).map(|i| i as f64 - 3.0).collect();
    let mut x = b.clone();
    s.solve(n + m, &mut x);
    assert!(residual(&k, &x, &b) < 1e-12);
}

/// A rank-deficient matrix: INFO(1) = 3 and the rank in INFO(2) (what makes Ipopt report a
/// singular system), and the solve still right for a consistent right-hand side.
#[test]
fn rank_deficient_matrix_is_reported_with_its_rank() {
    on_both_paths(rank_deficient_matrix_is_reported_with_its_rank_on);
}

fn rank_deficient_matrix_is_reported_with_its_rank_on() {
    // [I Jᵀ; J 0] with two equal rows of J: rank 3 of 4, exactly (integer arithmetic).
    let k = vec![
        vec![1.0, 0.0, 1.0, 1.0],
        vec![0.0, 1.0, 1.0, 1.0],
        vec![1.0, 1.0, 0.0, 0.0],
        vec![1.0, 1.0, 0.0, 0.0],
    ];
    let t = Triplets::lower_of(&k);
    let mut s = Ma27::analyse(&t, 5.0);
    assert_eq!(s.factor(&t), 3);
    assert_eq!(s.info[1], 3);
    // A consistent right-hand side: K (1, 2, 0.5, 0).
    let x_true = [1.0, 2.0, 0.5, 0.0];
    let b = mul(&k, &x_true);
    let mut x = b.clone();
    s.solve(4, &mut x);
    assert!(residual(&k, &x, &b) < 1e-12);
    // A null matrix: rank 0.
    let z = Triplets::lower_of(&[vec![0.0, 0.0], vec![0.0, 0.0]]);
    let mut s = Ma27::analyse(&z, 5.0);
    assert_eq!(s.factor(&z), 3);
    assert_eq!(s.info[1], 0);
    assert_eq!(s.info[14], 0);
}

/// Nearly singular but not exactly: no flag (MA27's `CNTL(3) = 0`), the tiny pivot's sign
/// counted, the solution exact.
#[test]
fn nearly_singular_matrix_is_factorized() {
    on_both_paths(nearly_singular_matrix_is_factorized_on);
}

fn nearly_singular_matrix_is_factorized_on() {
    let k = vec![vec![1.0, 0.0], vec![0.0, -1e-300]];
    let t = Triplets::lower_of(&k);
    let mut s = Ma27::analyse(&t, 5.0);
    assert_eq!(s.factor(&t), 0);
    assert_eq!(s.info[14], 1);
    let mut x = vec![3.0, -1e-300];
    s.solve(2, &mut x);
    assert_eq!(x, vec![3.0, 1.0]);
}

/// Too small `IW` (-3) and `A` (-4): INFO(2) says how much is needed, nothing is written, and
/// after growing (Ipopt's factor 2) the factorization succeeds. Then new values on the same
/// analysis (Ipopt's re-factorization) and repeated solves.
#[test]
fn space_errors_and_refactorization() {
    on_both_paths(space_errors_and_refactorization_on);
}

fn space_errors_and_refactorization_on() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let m1 = random_symmetric(&[3.0, -2.0, 1.0, -0.5, 4.0], &mut rng);
    let t1 = Triplets::lower_of(&m1);
    let mut s = Ma27::analyse(&t1, 5.0);
    s.iw = vec![-5; 3];
    let a_before = s.a.clone();
    assert_eq!(s.factor_once(&t1), -3);
    assert!(s.info[1] > 3);
    assert_eq!(s.iw, vec![-5; 3]);
    s.iw = vec![0; s.info[1] as usize];
    s.a = vec![0.0; t1.val.len() + 1];
    assert_eq!(s.factor_once(&t1), -4);
    assert!(s.info[1] as usize > t1.val.len() + 1);
    assert_eq!(&s.a[..t1.val.len()], &t1.val[..]);
    s.a = a_before;
    assert_eq!(s.factor(&t1), 0);
    assert_eq!(s.info[14], 2);

    // The same structure, new values with other inertia.
    let m2: Vec<Vec<f64>> = m1
        .iter()
        .enumerate()
        .map(|(i, r)| {
            r.iter()
                .enumerate()
                .map(|(j, &v)| if i == j { v - 10.0 } else { v })
                .collect()
        })
        .collect();
    let t2 = Triplets::lower_of(&m2);
    assert_eq!(t2.irn, t1.irn);
    assert_eq!(s.factor(&t2), 0);
    assert_eq!(s.info[14], 5);
    for k in 0..3 {
        let b: Vec<f64> = (0..5).map(|i| (i * k) as f64 - 1.0).collect();
        let mut x = b.clone();
        assert_eq!(s.solve(5, &mut x), 0);
        assert!(residual(&m2, &x, &b) < 1e-12);
    }

    // Growing from tiny arrays, as from a poor first estimate.
    let mut s = Ma27::analyse(&t1, 0.01);
    assert_eq!(s.factor(&t1), 0);
    assert!(s.grew >= 2);
}

/// Argument errors: N < 1 is -1, NZ < 0 is -2; entries out of range are ignored with the
/// warning INFO(1) = 1 and their count; duplicates are summed, either triangle accepted.
#[test]
fn argument_errors_and_warnings() {
    on_both_paths(argument_errors_and_warnings_on);
}

fn argument_errors_and_warnings_on() {
    let mut info = [0; 20];
    let (mut icntl, mut cntl) = ([0; 30], [0.0; 5]);
    let mut ikeep = [0; 3];
    let (mut nsteps, mut ops) = (0, 0.0);
    let mut iw = [0; 8];
    let mut iw1 = [0; 2];
    for (n, nz, code) in [(0, 0, -1), (1, -1, -2)] {
        // SAFETY: NZ <= 0 entries are read; the other arrays are large enough for N <= 1.
        unsafe {
            ma27id_(icntl.as_mut_ptr(), cntl.as_mut_ptr());
            ma27ad_(
                &n,
                &nz,
                [1].as_ptr(),
                [1].as_ptr(),
                iw.as_mut_ptr(),
                &8,
                ikeep.as_mut_ptr(),
                iw1.as_mut_ptr(),
                &mut nsteps,
                &0,
                icntl.as_ptr(),
                cntl.as_ptr(),
                info.as_mut_ptr(),
                &mut ops,
            );
        }
        assert_eq!(info[0], code);
    }
    // 2 × 2: (1,1) given twice (summed to 4), (1,2) given as (2,1), one entry out of range.
    let t = Triplets {
        n: 2,
        irn: vec![1, 1, 2, 3, 2],
        icn: vec![1, 1, 1, 1, 2],
        val: vec![1.0, 3.0, 2.0, 99.0, -1.0],
    };
    let mut s = Ma27::analyse(&t, 5.0);
    assert_eq!((s.info[0], s.info[1]), (1, 1));
    assert_eq!(s.factor(&t), 1);
    assert_eq!(s.info[1], 1);
    // [[4, 2], [2, -1]]: det -8, one negative eigenvalue.
    assert_eq!(s.info[14], 1);
    let mut x = vec![6.0, 1.0];
    s.solve(2, &mut x);
    assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 1.0).abs() < 1e-15);
}

/// MA27CD on arrays that hold no factorization: INFO(1) = -8, RHS untouched.
#[test]
fn solve_without_factorization_is_refused() {
    on_both_paths(solve_without_factorization_is_refused_on);
}

fn solve_without_factorization_is_refused_on() {
    let t = Triplets::lower_of(&[vec![1.0, 0.0], vec![0.0, 2.0]]);
    let mut s = Ma27::analyse(&t, 5.0);
    s.maxfrt = 2;
    let mut x = vec![1.0, 2.0];
    assert_eq!(s.solve(2, &mut x), -8);
    assert_eq!(x, vec![1.0, 2.0]);
}

/// The library as effopt builds and loads it: found by its path, SONAME libhsl.so.
#[test]
fn built_library_loads_by_path() {
    let path = effopt::nlp::linear_solver::load()
        .as_ref()
        .expect("libhsl.so is built with the crate");
    let bytes = std::fs::read(path).unwrap();
    let soname = b"libhsl.so\0";
    assert!(bytes.windows(soname.len()).any(|w| w == soname));
}

/// The CLI falls back to MUMPS when the library cannot be loaded, says so under --verbose,
/// and still solves.
#[test]
fn cli_falls_back_to_mumps_without_the_library() {
    for choice in [Some("ldl"), Some("auto")] {
        let out = tempfile::tempdir().unwrap();
        let mut cmd = Command::cargo_bin("effopt").unwrap();
        cmd.env("EFFOPT_LIBHSL", "/nonexistent/libhsl.so").args([
            "solve",
            "problems/jar-1.toml",
            "--no-figures",
            "--verbose",
        ]);
        if let Some(c) = choice {
            cmd.args(["--linear-solver", c]);
        }
        let run = cmd.arg("--out").arg(out.path()).output().unwrap();
        assert!(run.status.success());
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(stderr.matches("could not be loaded").count(), 1, "{stderr}");
        let solution: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.path().join("solution.json")).unwrap())
                .unwrap();
        assert_eq!(solution["status"], "solved");
        assert_eq!(solution["linear_solver"], "mumps");
    }
}

/// The CLI's answers agree between the linear solvers, and solution.json names the one used.
#[test]
fn cli_solves_agree_between_linear_solvers() {
    let mut objectives = Vec::new();
    for (choice, used) in [("mumps", "mumps"), ("ldl", "ldl")] {
        let out = tempfile::tempdir().unwrap();
        Command::cargo_bin("effopt")
            .unwrap()
            .args([
                "solve",
                "problems/jar-1.toml",
                "--no-figures",
                "--quiet",
                "--linear-solver",
                choice,
                "--out",
            ])
            .arg(out.path())
            .assert()
            .success();
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.path().join("solution.json")).unwrap())
                .unwrap();
        assert_eq!(s["status"], "solved");
        assert_eq!(s["linear_solver"], used);
        objectives.push(s["objective"].as_f64().unwrap());
    }
    assert!(
        objectives.iter().all(|o| (o - objectives[0]).abs() < 1e-6),
        "{objectives:?}"
    );
}

/// The rank rule of the null-pivot tolerance (sparse path): a tiny pivot is reported as rank
/// deficiency only on a row with a zero diagonal, i.e. an unregularized constraint row. The
/// KKT matrix `[I Jᵀ; J 0]` with two rows of `J` differing by `1e-13` is rank deficient at a
/// tolerance of `1e-10`; the same matrix regularized as Ipopt does it, by less than the
/// tolerance (`-1e-12` on the constraint rows' diagonal), is factorized with its exact inertia
/// (2 negative eigenvalues) and no rank deficiency, so that Ipopt does not raise its
/// perturbation again.
#[test]
fn null_pivot_rule_spares_regularized_constraint_rows() {
    let kkt = |delta_c: f64| {
        vec![
            vec![1.0, 0.0, 0.0, 1.0, 1.0],
            vec![0.0, 1.0, 0.0, 1.0, 1.0 + 1e-13],
            vec![0.0, 0.0, 1.0, 1.0, 1.0],
            vec![1.0, 1.0, 1.0, -delta_c, 0.0],
            vec![1.0, 1.0 + 1e-13, 1.0, 0.0, -delta_c],
        ]
    };
    let factor = |k: &[Vec<f64>]| {
        let t = Triplets::lower_of(k);
        let mut s = Ma27::analyse(&t, 5.0);
        let flag = s.factor(&t);
        (flag, s.info[1], s.info[14])
    };
    hsl::ma27::with_dense_max(0, || {
        hsl::ma27::with_null_pivot(1e-10, || {
            let (flag, rank, _) = factor(&kkt(0.0));
            assert_eq!((flag, rank), (3, 4), "unregularized");
            let (flag, _, negative) = factor(&kkt(1e-12));
            assert_eq!((flag, negative), (0, 2), "regularized");
        });
    });
}
