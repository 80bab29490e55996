//! The harness of the MA27 tests (tests/ldl_shim.rs, tests/ldl_shim_sparse.rs): the four
//! routines called as Ipopt's Ma27TSolverInterface calls them, and random symmetric matrices
//! of known inertia.

#![allow(dead_code)]

use hsl::ma27::with_dense_max;
use hsl::{ma27ad_, ma27bd_, ma27cd_, ma27id_, Int};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// A symmetric matrix as 1-based triplets (any triangle, duplicates allowed).
pub struct Triplets {
    pub n: usize,
    pub irn: Vec<Int>,
    pub icn: Vec<Int>,
    pub val: Vec<f64>,
}

impl Triplets {
    pub fn lower_of(m: &[Vec<f64>]) -> Self {
        let n = m.len();
        let (mut irn, mut icn, mut val) = (Vec::new(), Vec::new(), Vec::new());
        for (i, row) in m.iter().enumerate() {
            for (j, &v) in row.iter().enumerate().take(i + 1) {
                if v != 0.0 || i == j {
                    irn.push(i as Int + 1);
                    icn.push(j as Int + 1);
                    val.push(v);
                }
            }
        }
        Self { n, irn, icn, val }
    }
}

/// Ipopt's use of the four routines: defaults, analysis, arrays sized from INFO(5)/INFO(6)
/// times `factor`, factorization (growing on -3/-4), then solves.
pub struct Ma27 {
    pub icntl: [Int; 30],
    pub cntl: [f64; 5],
    pub ikeep: Vec<Int>,
    pub nsteps: Int,
    pub maxfrt: Int,
    pub a: Vec<f64>,
    pub iw: Vec<Int>,
    pub info: [Int; 20],
    pub grew: usize,
}

impl Ma27 {
    pub fn analyse(t: &Triplets, factor: f64) -> Self {
        let mut s = Self {
            icntl: [0; 30],
            cntl: [0.0; 5],
            ikeep: vec![0; 3 * t.n],
            nsteps: 0,
            maxfrt: 0,
            a: Vec::new(),
            iw: Vec::new(),
            info: [0; 20],
            grew: 0,
        };
        let (n, nz) = (t.n as Int, t.irn.len() as Int);
        let mut iw = vec![0; 2 * t.irn.len() + 3 * t.n + 1];
        let liw = iw.len() as Int;
        let mut iw1 = vec![0; 2 * t.n];
        let (iflag, mut ops) = (0, 0.0);
        // SAFETY: every array has the size the MA27 specification asks for.
        unsafe {
            ma27id_(s.icntl.as_mut_ptr(), s.cntl.as_mut_ptr());
            ma27ad_(
                &n,
                &nz,
                t.irn.as_ptr(),
                t.icn.as_ptr(),
                iw.as_mut_ptr(),
                &liw,
                s.ikeep.as_mut_ptr(),
                iw1.as_mut_ptr(),
                &mut s.nsteps,
                &iflag,
                s.icntl.as_ptr(),
                s.cntl.as_ptr(),
                s.info.as_mut_ptr(),
                &mut ops,
            );
        }
        s.a = vec![0.0; ((factor * f64::from(s.info[4])) as usize).max(t.val.len())];
        s.iw = vec![0; (factor * f64::from(s.info[5])) as usize];
        s
    }

    /// One MA27BD call with the values copied in; INFO(1).
    pub fn factor_once(&mut self, t: &Triplets) -> Int {
        self.a[..t.val.len()].copy_from_slice(&t.val);
        let (n, nz) = (t.n as Int, t.irn.len() as Int);
        let (la, liw) = (self.a.len() as Int, self.iw.len() as Int);
        let mut iw1 = vec![0; t.n];
        // SAFETY: sizes as the specification asks; LA and LIW are the arrays' lengths.
        unsafe {
            ma27bd_(
                &n,
                &nz,
                t.irn.as_ptr(),
                t.icn.as_ptr(),
                self.a.as_mut_ptr(),
                &la,
                self.iw.as_mut_ptr(),
                &liw,
                self.ikeep.as_mut_ptr(),
                &self.nsteps,
                &mut self.maxfrt,
                iw1.as_mut_ptr(),
                self.icntl.as_ptr(),
                self.cntl.as_ptr(),
                self.info.as_mut_ptr(),
            );
        }
        self.info[0]
    }

    /// Factorizes, growing the arrays to twice INFO(2) as Ipopt does on -3 / -4.
    pub fn factor(&mut self, t: &Triplets) -> Int {
        loop {
            match self.factor_once(t) {
                -3 => self.iw = vec![0; 2 * self.info[1] as usize],
                -4 => self.a = vec![0.0; 2 * self.info[1] as usize],
                flag => return flag,
            }
            self.grew += 1;
        }
    }

    /// MA27CD with a 20-entry INFO whose entries 2..20 must stay untouched.
    pub fn solve(&self, n: usize, rhs: &mut [f64]) -> Int {
        let mut w = vec![0.0; self.maxfrt.max(0) as usize];
        let mut iw1 = vec![0; self.nsteps.max(1) as usize];
        let mut info = [77; 20];
        let (n, la, liw) = (n as Int, self.a.len() as Int, self.iw.len() as Int);
        // SAFETY: sizes as the specification asks.
        unsafe {
            ma27cd_(
                &n,
                self.a.as_ptr(),
                &la,
                self.iw.as_ptr(),
                &liw,
                w.as_mut_ptr(),
                &self.maxfrt,
                rhs.as_mut_ptr(),
                iw1.as_mut_ptr(),
                &self.nsteps,
                self.icntl.as_ptr(),
                info.as_mut_ptr(),
            );
        }
        assert!(
            info[1..].iter().all(|&v| v == 77),
            "MA27CD wrote past INFO(1)"
        );
        info[0]
    }
}

pub fn mul(m: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    m.iter()
        .map(|row| row.iter().zip(x).map(|(a, b)| a * b).sum())
        .collect()
}

/// `Q diag(eigenvalues) Qᵀ` with `Q` a product of random Householder reflections, with entries
/// below `drop` zeroed symmetrically afterwards only when `drop` > 0 (then the inertia is not
/// known; used for the residual tests).
pub fn random_symmetric(eigenvalues: &[f64], rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let n = eigenvalues.len();
    let mut m: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| if i == j { eigenvalues[i] } else { 0.0 })
                .collect()
        })
        .collect();
    for _ in 0..3 {
        let v: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let vv: f64 = v.iter().map(|x| x * x).sum();
        if vv < 1e-3 {
            continue;
        }
        // M <- H M H with H = I - 2 v vᵀ / vᵀv.
        let mv = mul(&m, &v);
        let vmv: f64 = v.iter().zip(&mv).map(|(a, b)| a * b).sum();
        for i in 0..n {
            for j in 0..n {
                m[i][j] +=
                    -2.0 * (v[i] * mv[j] + mv[i] * v[j]) / vv + 4.0 * vmv * v[i] * v[j] / (vv * vv);
            }
        }
    }
    m
}

pub fn residual(m: &[Vec<f64>], x: &[f64], b: &[f64]) -> f64 {
    let scale = m
        .iter()
        .flatten()
        .fold(0.0_f64, |a, v| a.max(v.abs()))
        .max(1.0);
    mul(m, x)
        .iter()
        .zip(b)
        .fold(0.0_f64, |a, (p, q)| a.max((p - q).abs()))
        / scale
}

/// Runs `f` with the library's size threshold as shipped (these small matrices take the dense
/// path) and again with every matrix sent to the sparse path.
pub fn on_both_paths(f: fn()) {
    f();
    with_dense_max(0, f);
}

/// `m` with rows and columns in the order `p` (`p[i]` is the old index of new row `i`).
pub fn permuted(m: &[Vec<f64>], p: &[usize]) -> Vec<Vec<f64>> {
    p.iter()
        .map(|&i| p.iter().map(|&j| m[i][j]).collect())
        .collect()
}

pub fn shuffled(n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        p.swap(i, rng.random_range(0..=i));
    }
    p
}

/// Factorizes on the sparse path: the flag and the negative eigenvalues, after a solve whose
/// residual must be small.
pub fn sparse_solve(m: &[Vec<f64>], rng: &mut ChaCha8Rng) -> (Int, Int, f64) {
    with_dense_max(0, || {
        let t = Triplets::lower_of(m);
        let mut s = Ma27::analyse(&t, 1.0);
        assert!(s.ikeep[2 * t.n] >= 1, "the sparse path was not taken");
        let flag = s.factor(&t);
        let b: Vec<f64> = (0..t.n).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut x = b.clone();
        assert_eq!(s.solve(t.n, &mut x), 0);
        (flag, s.info[14], residual(m, &x, &b))
    })
}
