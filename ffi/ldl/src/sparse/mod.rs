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
mod front;
pub mod ordering;
pub mod scaling;
mod solve;
pub use analysis::{analyse, Analysis, NEMIN};
pub use solve::{solve, Malformed};
pub use workspace::Workspace;
mod workspace;
use front::{bunch_kaufman, try_pivot, Front, Pivot};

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

/// The lower triangle of `M` in positions: for each column `j`, the entries `(i, v)`, `i >= j`
/// (duplicates allowed: they are summed).
#[derive(Debug, Clone, Default)]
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
        let mut cols = Columns::default();
        cols.fill(n, entries);
        cols
    }

    /// [`Columns::new`] into these arrays, which keep their space (a factorization per
    /// matrix of one structure then allocates nothing here).
    pub fn fill(&mut self, n: usize, entries: impl Iterator<Item = (usize, usize, f64)> + Clone) {
        self.lay_out(n, entries.clone().map(|(i, j, _)| (i, j)));
        let Columns { start, row, value } = self;
        for (i, j, v) in entries {
            let c = i.min(j);
            let at = start[c + 1];
            start[c + 1] += 1;
            row[at] = i.max(j);
            value[at] = v;
        }
        start.truncate(n + 1);
    }

    /// The columns' layout for the entries `(i, j)` (either triangle): `start[c + 1]` the first
    /// place of column `c` (advanced by the caller as it places each entry, so that it ends as
    /// `start[c + 2]` did), rows and values zeroed to the entries' count.
    fn lay_out(&mut self, n: usize, entries: impl Iterator<Item = (usize, usize)>) {
        let Columns { start, row, value } = self;
        start.clear();
        start.resize(n + 2, 0);
        for (i, j) in entries {
            start[i.min(j) + 2] += 1;
        }
        for j in 0..n {
            start[j + 2] += start[j + 1];
        }
        let len = start[n + 1];
        row.clear();
        row.resize(len, 0);
        value.clear();
        value.resize(len, 0.0);
    }

    /// The pattern of [`Columns::fill`] for the entries `(i, j)` (positions, either triangle):
    /// the column starts and rows, the values zero, and in `slot[k]` where the value of entry
    /// `k` goes in [`Columns::value`]. Writing `value[slot[k]] = v_k` then gives the columns
    /// [`Columns::fill`] gives for the entries `(i, j, v_k)`, bit for bit, without sorting
    /// them again (a factorization per matrix of one pattern).
    pub fn fill_pattern(
        &mut self,
        n: usize,
        entries: impl Iterator<Item = (usize, usize)> + Clone,
        slot: &mut Vec<usize>,
    ) {
        self.lay_out(n, entries.clone());
        let Columns { start, row, .. } = self;
        slot.clear();
        for (i, j) in entries {
            let c = i.min(j);
            let at = start[c + 1];
            start[c + 1] += 1;
            row[at] = i.max(j);
            slot.push(at);
        }
        start.truncate(n + 1);
    }
}

/// Factorizes `M` (its lower triangle in `cols`, positions) with the tree and supernodes of
/// `an`, writing the variables `var_of[position]` into the factors. `u` is the threshold of the
/// pivot tests, `zero_tol` the modulus at or below which a column is taken as null, `null_tol`
/// the modulus at or below which a pivot that was taken is counted in [`Inertia::near_null`].
/// [`crate::stop::Stopped`] when the stop hook ([`crate::stop`], polled before each pivot
/// step) asked to stop. A fresh [`Workspace`] for one factorization; see [`factorize_in`].
pub fn factorize(
    cols: &Columns,
    an: &Analysis,
    var_of: &[usize],
    u: f64,
    zero_tol: f64,
    null_tol: f64,
) -> Result<(Factors, Inertia), crate::stop::Stopped> {
    let mut ws = Workspace::new();
    let inertia = factorize_in(&mut ws, cols, an, var_of, u, zero_tol, null_tol)?;
    Ok((ws.take_factors(), inertia))
}

/// [`factorize`] with the work arrays of `ws`, which keeps them (grown, never shrunk) for the
/// next call and holds the factors ([`Workspace::factors`]): a sequence of factorizations
/// allocates only while it meets larger fronts or factors than before. Same factors and
/// inertia, bit for bit, as [`factorize`], whatever `ws` factorized before.
pub fn factorize_in(
    ws: &mut Workspace,
    cols: &Columns,
    an: &Analysis,
    var_of: &[usize],
    u: f64,
    zero_tol: f64,
    null_tol: f64,
) -> Result<Inertia, crate::stop::Stopped> {
    let n = an.parent.len();
    let Workspace {
        supernode,
        first,
        local,
        delays,
        rows,
        front: buf,
        kinds,
        blocks,
        map,
        factors: out,
    } = ws;
    supernode.clear();
    supernode.resize(n, 0);
    first.clear();
    for (k, sn) in supernode.iter_mut().enumerate() {
        if an.starts[k] {
            first.push(k);
        }
        *sn = first.len() - 1;
    }
    let ns = first.len();
    first.push(n);
    blocks.reset(ns);
    out.ints.clear();
    out.ints.resize(HEADER, 0);
    out.ints.reserve(an.ints);
    out.reals.clear();
    out.reals.reserve(an.reals);
    let mut inertia = Inertia::default();
    // A factorization that stopped may have left rows marked: all are reset.
    local.clear();
    local.resize(n, NONE);
    // Times each position was delayed so far (its threshold: `row_threshold`).
    delays.clear();
    delays.resize(n, 0);
    for s in 0..ns {
        let (lo, hi) = (first[s], first[s + 1]);
        let children = || {
            std::iter::successors(Some(blocks.first(s)).filter(|&b| b != NONE), |&b| {
                Some(blocks.next(b)).filter(|&b| b != NONE)
            })
            .map(|b| blocks.get(b))
        };
        // The front's rows: delayed pivots, own columns (the fully summed), then the rest.
        rows.clear();
        for c in children() {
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
        for c in children() {
            for &r in &c.rows[c.delayed..] {
                push(r, rows);
            }
        }
        for j in lo..hi {
            for &r in &cols.row[cols.start[j]..cols.start[j + 1]] {
                push(r, rows);
            }
        }
        let f = rows.len();
        inertia.max_front = inertia.max_front.max(f);
        // Only the lower triangle of the front is ever read or written (assembly, pivots,
        // factors, contribution block): only it is zeroed, half the writes of the square.
        if buf.len() < f * f {
            buf.resize(f * f, 0.0);
        }
        for j in 0..f {
            buf[j + j * f..(j + 1) * f].fill(0.0);
        }
        let front: &mut [f64] = &mut buf[..f * f];
        // Assembly: own columns, then extend-add of the children.
        for j in lo..hi {
            let lj = local[j];
            for (&r, &v) in cols.row[cols.start[j]..cols.start[j + 1]]
                .iter()
                .zip(&cols.value[cols.start[j]..cols.start[j + 1]])
            {
                let li = local[r];
                let (a, b) = (li.max(lj), li.min(lj));
                front[a + b * f] += v;
            }
        }
        for c in children() {
            let m = c.rows.len();
            // The front's row of each of the block's rows, looked up once per block.
            map.clear();
            map.extend(c.rows.iter().map(|&r| local[r]));
            let mut o = 0;
            for cj in 0..m {
                let lj = map[cj];
                for (&li, &v) in map[cj..].iter().zip(&c.values[o..o + m - cj]) {
                    let (a, b) = (li.max(lj), li.min(lj));
                    front[a + b * f] += v;
                }
                o += m - cj;
            }
        }
        blocks.free(s);
        // Partial factorization of the fully summed rows.
        let root = an.parent[hi - 1] == NONE;
        let mut fr = Front {
            f,
            a: &mut buf[..f * f],
        };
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
                    bring(k, e, &mut fr, rows);
                    for i in e..f {
                        fr.a[i + e * f] = 0.0;
                    }
                    kinds.push(PIVOT_ZERO);
                    inertia.zero += 1;
                    e += 1;
                }
                Pivot::One(k) => {
                    bring(k, e, &mut fr, rows);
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
                    bring(k, e, &mut fr, rows);
                    bring(r, e + 1, &mut fr, rows);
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
        out.ints.extend_from_slice(kinds);
        for c in 0..e {
            out.reals.extend_from_slice(&buf[c + c * f..(c + 1) * f]);
        }
        for &r in rows.iter() {
            local[r] = NONE;
        }
        if e < f {
            let parent = an.parent[hi - 1];
            // A root cannot delay (its rows are all fully summed and `choose` always picks).
            debug_assert!(parent != NONE);
            if parent != NONE {
                blocks.push(supernode[parent], &rows[e..], nfs - e, buf, f, e);
            }
        }
    }
    out.ints[0] = ns as i32;
    out.ints[1] = out.reals.len() as i32;
    out.ints[2] = out.ints.len() as i32;
    Ok(inertia)
}
