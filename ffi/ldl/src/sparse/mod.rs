//! A multifrontal LDLᵀ of a sparse symmetric indefinite matrix with 1 × 1 and 2 × 2 pivots and
//! delayed pivots, for the systems too large for [`crate::dense`].
//!
//! The matrix `M` (n × n) is taken in a fill-reducing order (the positions of
//! [`crate::ma27`]'s analysis). [`analyse`] computes once per structure the elimination tree of
//! the ordered pattern and its fundamental supernodes (chains of columns with nested structure,
//! Liu 1992, "The multifrontal method for sparse matrix solution: theory and practice").
//! [`factorize`] then visits the supernodes children first. Each one assembles a dense front:
//! its own columns of `M` plus the contribution blocks of its children (extend-add). Its fully
//! summed variables (its own columns and those its children could not eliminate) are
//! eliminated with pivots that pass a threshold test on their whole column in the front (a
//! 1 × 1 pivot `|a_kk| >= u max_i |a_ik|`; a 2 × 2 pivot whose inverse times the columns'
//! largest other entries stays below `1/u`, as in Duff & Reid 1983, "The multifrontal solution
//! of indefinite sparse symmetric linear equations"). A variable no pivot passes for is delayed
//! to the parent, where more of its column is summed; at a root every row is fully summed, and
//! Bunch & Kaufman's rule chooses the pivots that remain. In a front that carries at least
//! [`RELAX_FRONT_DELAYS`] delayed rows, and anywhere for a row delayed more than
//! [`FREE_DELAYS`] times, each delay divides the threshold its pivot is tested with by
//! [`RELAX_PER_DELAY`], down to [`MIN_THRESHOLD`] ([`row_threshold`]):
//! without that bound, on Ipopt's KKT matrices in its restoration phase
//! thousands of constraint rows whose pivots fell just below `u` (ratios `1e-8..1e-4` at
//! `u = 1e-4`) were carried up long chains of supernodes, fronts of 3 000 rows each, and one
//! factorization took minutes (docs/benchmarks.md). The inertia is that of the computed
//! block diagonal `D` (Sylvester's law), so it is exact for the factorization used.
//!
//! The factors are written as two flat arrays (integers and reals) that [`solve`] reads; the
//! MA27 interface stores them in the caller's `IW` and `A`.

/// No parent (a root of the elimination forest).
pub const NONE: usize = usize::MAX;
/// The pivot-kind codes of [`crate::dense`], shared by both paths.
use crate::dense::{PIVOT_1X1, PIVOT_2X2_FIRST, PIVOT_2X2_SECOND, PIVOT_ZERO};

mod analysis;
pub mod ordering;
pub mod scaling;
mod solve;
pub use analysis::{analyse, Analysis, NEMIN};
pub use solve::{solve, Malformed};

/// `α = (1 + √17) / 8` of Bunch & Kaufman's rule (the roots' fallback).
const ALPHA: f64 = 0.640_388_203_202_208_4;

/// Each delay of a row divides the threshold of its pivot tests by this ([`row_threshold`]).
pub const RELAX_PER_DELAY: f64 = 10.0;

/// The least threshold a delayed row is tested with: Ipopt's default `ma27_pivtol` (MA27's
/// `CNTL(1)` as Ipopt sets it unless told otherwise), so that no pivot is taken that MA27
/// under Ipopt's defaults would refuse. A caller's smaller `u` is kept.
pub const MIN_THRESHOLD: f64 = 1e-8;

/// A front into which at least this many delayed rows were carried tests them (and its own
/// rows) with [`row_threshold`]; smaller fronts test every row at `u`, as MA27 does. Below
/// it the delays cost little and the rows usually pass in the parent; a cascade (thousands of
/// rows carried up a chain of supernodes, each front eliminating its 16 own columns and few
/// of the delayed ones) is what the relaxation stops. Measured on 2026-12-17 on
/// problems/square-slide.toml (`--linear-solver ldl`): relaxing only in fronts that carry 200
/// or 256 delayed rows leaves its solve as it was (217 iterations, `solved`), relaxing from a
/// row's second delay on in every front ended it `feasible` after 1 134 (the iteration paths
/// depend on the rounding).
pub const RELAX_FRONT_DELAYS: usize = 256;

/// Delays of a row after which its threshold falls in any front (see [`row_threshold`]).
/// Measured on problems/square-slide.toml (2026-12-17, one run each): relaxing after 3 delays
/// took 129 iterations (`solved`), after 2 322 (`solved`), after 1 1 134 (`feasible`), never
/// 217 (`solved`).
pub const FREE_DELAYS: u8 = 3;

/// The threshold of the pivot tests of a row delayed `delays` times, for the caller's `u`:
/// in a `crowded` front (one that carries at least [`RELAX_FRONT_DELAYS`] delayed rows)
/// `u / RELAX_PER_DELAY^delays`, elsewhere `u / RELAX_PER_DELAY^(delays - FREE_DELAYS)` once
/// `delays` exceeds [`FREE_DELAYS`] (else `u`), never below `min(u, MIN_THRESHOLD)`. The bound keeps a row whose
/// pivot stays just below `u` from being passed up every front to the root (the delays, and
/// the dense work of the fronts they grow, stay bounded), while each pivot still passes a
/// threshold test: the growth of `L`'s entries per pivot is at most `1 / threshold`.
#[inline]
pub fn row_threshold(u: f64, delays: u8, crowded: bool) -> f64 {
    let relaxations = if crowded {
        delays
    } else {
        delays.saturating_sub(FREE_DELAYS)
    };
    (u / RELAX_PER_DELAY.powi(i32::from(relaxations))).max(u.min(MIN_THRESHOLD))
}

/// Integers of the header [`factorize`] writes first.
pub const HEADER: usize = 3;

/// What a factorization found, beside the factors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Inertia {
    /// Negative eigenvalues of `D`.
    pub negative: usize,
    /// Zero pivots.
    pub zero: usize,
    /// Pivots of modulus at most the `null_tol` of [`factorize`] (a 2 × 2 block counts when
    /// its eigenvalue of least modulus is): kept in the factors, but reported as null.
    pub near_null: usize,
    /// Number of 2 × 2 blocks.
    pub two_by_two: usize,
    /// Pivots delayed from a front to its parent, counted once per delay.
    pub delayed: usize,
    /// Largest front, rows.
    pub max_front: usize,
}

/// The factors: integers (per front: its size `f`, its pivots `p`, the `f` variables of its
/// rows, the `p` pivot kinds) and reals (per front and pivot column `c`, its entries in rows
/// `c..f`: `D` on the diagonal, `D`'s off-diagonal in row `c + 1` of a 2 × 2 block's first
/// column, `L` below).
#[derive(Debug, Clone, Default)]
pub struct Factors {
    /// Integer stream; the first [`HEADER`] words are the number of fronts, of reals and of
    /// integers.
    pub ints: Vec<i32>,
    /// Real stream.
    pub reals: Vec<f64>,
}

/// A contribution block waiting for its parent: its rows (positions; the first `delayed` are
/// pivots passed up) and its lower triangle, column-major in a full square.
struct Contribution {
    rows: Vec<usize>,
    delayed: usize,
    values: Vec<f64>,
}

/// A dense front of `f` rows, lower triangle of a column-major square.
struct Front<'a> {
    f: usize,
    a: &'a mut [f64],
}

impl Front<'_> {
    #[inline]
    fn get(&self, i: usize, j: usize) -> f64 {
        if i >= j {
            self.a[i + j * self.f]
        } else {
            self.a[j + i * self.f]
        }
    }

    /// Largest modulus in column `k` over the active rows `e..f`, skipping `k` and `skip`.
    fn col_max(&self, e: usize, k: usize, skip: usize) -> f64 {
        let mut m: f64 = 0.0;
        for i in e..self.f {
            if i != k && i != skip {
                m = m.max(self.get(i, k).abs());
            }
        }
        m
    }

    /// Swaps rows and columns `p < q` (the rows of the columns of L already computed too).
    fn swap(&mut self, p: usize, q: usize) {
        let f = self.f;
        for c in 0..p {
            self.a.swap(p + c * f, q + c * f);
        }
        self.a.swap(p + p * f, q + q * f);
        for i in p + 1..q {
            self.a.swap(i + p * f, q + i * f);
        }
        for i in q + 1..f {
            self.a.swap(i + p * f, i + q * f);
        }
    }

    /// Eliminates the 1 × 1 pivot at `e`.
    fn eliminate_1x1(&mut self, e: usize) {
        let f = self.f;
        let d = self.a[e + e * f];
        let (head, tail) = self.a.split_at_mut((e + 1) * f);
        let ce = &mut head[e * f..];
        for j in e + 1..f {
            let lj = ce[j] / d;
            if lj != 0.0 {
                let cj = &mut tail[(j - e - 1) * f..(j - e) * f];
                for i in j..f {
                    cj[i] -= ce[i] * lj;
                }
            }
        }
        for v in &mut ce[e + 1..f] {
            *v /= d;
        }
    }

    /// Eliminates the 2 × 2 pivot at `e, e + 1`.
    fn eliminate_2x2(&mut self, e: usize) {
        let f = self.f;
        let (d11, d21, d22) = (
            self.a[e + e * f],
            self.a[e + 1 + e * f],
            self.a[e + 1 + (e + 1) * f],
        );
        let det = d11 * d22 - d21 * d21;
        let (head, tail) = self.a.split_at_mut((e + 2) * f);
        let (c1, c2) = head[e * f..].split_at_mut(f);
        for j in e + 2..f {
            let l1 = (c1[j] * d22 - c2[j] * d21) / det;
            let l2 = (c2[j] * d11 - c1[j] * d21) / det;
            if l1 != 0.0 || l2 != 0.0 {
                let cj = &mut tail[(j - e - 2) * f..(j - e - 1) * f];
                for i in j..f {
                    cj[i] -= c1[i] * l1 + c2[i] * l2;
                }
            }
        }
        for i in e + 2..f {
            let (x1, x2) = (c1[i], c2[i]);
            c1[i] = (x1 * d22 - x2 * d21) / det;
            c2[i] = (x2 * d11 - x1 * d21) / det;
        }
    }
}

/// A pivot choice.
enum Pivot {
    Zero(usize),
    One(usize),
    Two(usize, usize),
}

/// Tests the fully summed row `e` as the next pivot: `None` when no pivot at `e` passes the
/// threshold `u` (a 1 × 1 on `e`, or a 2 × 2 with the fully summed row of `e..nfs` largest in
/// column `e`).
fn try_pivot(fr: &Front, e: usize, nfs: usize, u: f64, zero_tol: f64) -> Option<Pivot> {
    let akk = fr.get(e, e).abs();
    let gk = fr.col_max(e, e, e);
    if akk.max(gk) <= zero_tol {
        // The column is null in the front and stays null: no later front holds its row.
        return Some(Pivot::Zero(e));
    }
    if akk >= u * gk {
        return Some(Pivot::One(e));
    }
    let (mut r, mut ark) = (NONE, 0.0_f64);
    for i in e + 1..nfs {
        if fr.get(i, e).abs() > ark {
            ark = fr.get(i, e).abs();
            r = i;
        }
    }
    if r == NONE {
        return None;
    }
    let (gk2, gr2) = (fr.col_max(e, e, r), fr.col_max(e, r, e));
    let (a11, a21, a22) = (fr.get(e, e), fr.get(r, e), fr.get(r, r));
    let det = (a11 * a22 - a21 * a21).abs();
    let passes = det > 0.0
        && (a22.abs() * gk2 + a21.abs() * gr2) * u <= det
        && (a21.abs() * gk2 + a11.abs() * gr2) * u <= det;
    passes.then_some(Pivot::Two(e, r))
}

/// Bunch & Kaufman's rule on column `e` of a front whose rows `e..nfs` are all the rows left
/// (a root): it always gives a pivot.
fn bunch_kaufman(fr: &Front, e: usize, nfs: usize, zero_tol: f64) -> Pivot {
    let akk = fr.get(e, e).abs();
    let (mut r, mut gk) = (e, 0.0_f64);
    for i in e + 1..nfs {
        if fr.get(i, e).abs() > gk {
            gk = fr.get(i, e).abs();
            r = i;
        }
    }
    if akk.max(gk) <= zero_tol {
        return Pivot::Zero(e);
    }
    if akk >= ALPHA * gk {
        return Pivot::One(e);
    }
    let gr = fr.col_max(e, r, r);
    if akk * gr >= ALPHA * gk * gk {
        Pivot::One(e)
    } else if fr.get(r, r).abs() >= ALPHA * gr {
        Pivot::One(r)
    } else {
        Pivot::Two(e, r)
    }
}

/// The lower triangle of `M` in positions: for each column `j`, the entries `(i, v)`, `i >= j`
/// (duplicates allowed: they are summed).
pub struct Columns {
    /// Column starts, `n + 1`.
    pub start: Vec<usize>,
    /// Row positions.
    pub row: Vec<usize>,
    /// Values.
    pub value: Vec<f64>,
}

impl Columns {
    /// Sorts the entries `(i, j, v)` (positions, either triangle) into columns.
    pub fn new(n: usize, entries: impl Iterator<Item = (usize, usize, f64)> + Clone) -> Self {
        let mut start = vec![0usize; n + 2];
        for (i, j, _) in entries.clone() {
            start[i.min(j) + 2] += 1;
        }
        for j in 0..n {
            start[j + 2] += start[j + 1];
        }
        let len = start[n + 1];
        let (mut row, mut value) = (vec![0usize; len], vec![0.0; len]);
        for (i, j, v) in entries {
            let c = i.min(j);
            let at = start[c + 1];
            start[c + 1] += 1;
            row[at] = i.max(j);
            value[at] = v;
        }
        start.truncate(n + 1);
        Columns { start, row, value }
    }
}

/// Factorizes `M` (its lower triangle in `cols`, positions) with the tree and supernodes of
/// `an`, writing the variables `var_of[position]` into the factors. `u` is the threshold of the
/// pivot tests, `zero_tol` the modulus at or below which a column is taken as null, `null_tol`
/// the modulus at or below which a pivot that was taken is counted in [`Inertia::near_null`].
/// [`crate::stop::Stopped`] when the stop hook ([`crate::stop`], polled before each pivot
/// step) asked to stop.
pub fn factorize(
    cols: &Columns,
    an: &Analysis,
    var_of: &[usize],
    u: f64,
    zero_tol: f64,
    null_tol: f64,
) -> Result<(Factors, Inertia), crate::stop::Stopped> {
    let n = an.parent.len();
    let mut supernode = vec![0usize; n];
    let mut first = Vec::new();
    for (k, sn) in supernode.iter_mut().enumerate() {
        if an.starts[k] {
            first.push(k);
        }
        *sn = first.len() - 1;
    }
    let ns = first.len();
    first.push(n);
    let mut pending: Vec<Vec<Contribution>> = (0..ns).map(|_| Vec::new()).collect();
    let mut out = Factors {
        ints: vec![0; HEADER],
        reals: Vec::with_capacity(an.reals),
    };
    out.ints.reserve(an.ints);
    let mut inertia = Inertia::default();
    let mut local = vec![NONE; n];
    // Times each position was delayed so far (its threshold: `row_threshold`).
    let mut delays = vec![0u8; n];
    let mut rows: Vec<usize> = Vec::new();
    let mut buf: Vec<f64> = Vec::new();
    let mut kinds: Vec<i32> = Vec::new();
    for s in 0..ns {
        let (lo, hi) = (first[s], first[s + 1]);
        let children = std::mem::take(&mut pending[s]);
        // The front's rows: delayed pivots, own columns (the fully summed), then the rest.
        rows.clear();
        for c in &children {
            rows.extend_from_slice(&c.rows[..c.delayed]);
        }
        rows.extend(lo..hi);
        let nfs = rows.len();
        let delayed_in = nfs - (hi - lo);
        for (l, &r) in rows.iter().enumerate() {
            local[r] = l;
        }
        let mut push = |r: usize, rows: &mut Vec<usize>| {
            if local[r] == NONE {
                local[r] = rows.len();
                rows.push(r);
            }
        };
        for c in &children {
            for &r in &c.rows[c.delayed..] {
                push(r, &mut rows);
            }
        }
        for j in lo..hi {
            for &r in &cols.row[cols.start[j]..cols.start[j + 1]] {
                push(r, &mut rows);
            }
        }
        let f = rows.len();
        inertia.max_front = inertia.max_front.max(f);
        buf.clear();
        buf.resize(f * f, 0.0);
        // Assembly: own columns, then extend-add of the children.
        for j in lo..hi {
            let lj = local[j];
            for at in cols.start[j]..cols.start[j + 1] {
                let li = local[cols.row[at]];
                let (a, b) = (li.max(lj), li.min(lj));
                buf[a + b * f] += cols.value[at];
            }
        }
        for c in &children {
            let m = c.rows.len();
            for (cj, &rj) in c.rows.iter().enumerate() {
                let lj = local[rj];
                for ci in cj..m {
                    let li = local[c.rows[ci]];
                    let (a, b) = (li.max(lj), li.min(lj));
                    buf[a + b * f] += c.values[ci + cj * m];
                }
            }
        }
        drop(children);
        // Partial factorization of the fully summed rows.
        let root = an.parent[hi - 1] == NONE;
        let mut fr = Front { f, a: &mut buf };
        kinds.clear();
        let mut e = 0;
        // Rows that failed since the last full pass sit at the end of the fully summed block;
        // one more pass over them follows any progress, after which they are delayed.
        let (mut failed, mut progress) = (0, false);
        while e < nfs {
            if crate::stop::requested() {
                return Err(crate::stop::Stopped);
            }
            let p = if root {
                // Every row of a root front is fully summed: Bunch & Kaufman's rule, stable
                // on its own, without the threshold passes.
                bunch_kaufman(&fr, e, nfs, zero_tol)
            } else if e < nfs - failed {
                let ue = row_threshold(u, delays[rows[e]], delayed_in >= RELAX_FRONT_DELAYS);
                match try_pivot(&fr, e, nfs, ue, zero_tol) {
                    Some(p) => p,
                    None => {
                        failed += 1;
                        if e != nfs - failed {
                            fr.swap(e, nfs - failed);
                            rows.swap(e, nfs - failed);
                        }
                        continue;
                    }
                }
            } else if progress {
                (failed, progress) = (0, false);
                continue;
            } else {
                break;
            };
            progress = true;
            let bring = |from: usize, to: usize, fr: &mut Front, rows: &mut Vec<usize>| {
                if from != to {
                    fr.swap(to, from);
                    rows.swap(to, from);
                }
            };
            match p {
                Pivot::Zero(k) => {
                    bring(k, e, &mut fr, &mut rows);
                    for i in e..f {
                        fr.a[i + e * f] = 0.0;
                    }
                    kinds.push(PIVOT_ZERO);
                    inertia.zero += 1;
                    e += 1;
                }
                Pivot::One(k) => {
                    bring(k, e, &mut fr, &mut rows);
                    if fr.a[e + e * f] < 0.0 {
                        inertia.negative += 1;
                    }
                    if fr.a[e + e * f].abs() <= null_tol {
                        inertia.near_null += 1;
                    }
                    fr.eliminate_1x1(e);
                    kinds.push(PIVOT_1X1);
                    e += 1;
                }
                Pivot::Two(k, r) => {
                    // Bring k to e and r to e + 1 (r may sit at e, where k goes).
                    let r = if r == e { k } else { r };
                    bring(k, e, &mut fr, &mut rows);
                    bring(r, e + 1, &mut fr, &mut rows);
                    let (d11, d21, d22) = (
                        fr.a[e + e * f],
                        fr.a[e + 1 + e * f],
                        fr.a[e + 1 + (e + 1) * f],
                    );
                    let det = d11 * d22 - d21 * d21;
                    if det < 0.0 {
                        inertia.negative += 1;
                    } else if d11 + d22 < 0.0 {
                        inertia.negative += 2;
                    }
                    // The block's eigenvalue of least modulus: |det| over the largest one.
                    let half = 0.5 * (d11 + d22);
                    let largest = half.abs() + (half * half - det).max(0.0).sqrt();
                    if det.abs() <= null_tol * largest {
                        inertia.near_null += 1;
                    }
                    fr.eliminate_2x2(e);
                    kinds.extend([PIVOT_2X2_FIRST, PIVOT_2X2_SECOND]);
                    inertia.two_by_two += 1;
                    e += 2;
                }
            }
        }
        inertia.delayed += nfs - e;
        for &r in &rows[e..nfs] {
            delays[r] = delays[r].saturating_add(1);
        }
        // The factors of this front.
        out.ints.extend([f as i32, e as i32]);
        out.ints.extend(rows.iter().map(|&r| var_of[r] as i32));
        out.ints.extend_from_slice(&kinds);
        for c in 0..e {
            out.reals.extend_from_slice(&buf[c + c * f..(c + 1) * f]);
        }
        for &r in &rows {
            local[r] = NONE;
        }
        if e < f {
            let m = f - e;
            let mut values = vec![0.0; m * m];
            for j in 0..m {
                values[j + j * m..(j + 1) * m]
                    .copy_from_slice(&buf[(e + j) + (e + j) * f..(e + j + 1) * f]);
            }
            let parent = an.parent[hi - 1];
            // A root cannot delay (its rows are all fully summed and `choose` always picks).
            debug_assert!(parent != NONE);
            if parent != NONE {
                pending[supernode[parent]].push(Contribution {
                    rows: rows[e..].to_vec(),
                    delayed: nfs - e,
                    values,
                });
            }
        }
    }
    out.ints[0] = ns as i32;
    out.ints[1] = out.reals.len() as i32;
    out.ints[2] = out.ints.len() as i32;
    Ok((out, inertia))
}
