//! `ma27bd_`'s sparse path: the analysis kept in `IKEEP`, the multifrontal factorization
//! ([`crate::sparse`]) and the copy of its factors into the caller's `IW` and `A`.

use std::cell::{Cell, RefCell};
use std::slice;

use super::{parameter, to_int, valid_order, with_override, Int, BAD_HANDLE, HEADER, MAGIC_SPARSE};
use crate::sparse::{self, ordering};

/// `IKEEP(1,3)` of the sparse path when the order is AMD's of the pattern, to be replaced at
/// the first factorization by one that uses the values ([`refine_order`]).
pub(super) const PATTERN_ORDER: Int = 1;
/// `IKEEP(1,3)` of the sparse path when the order is final: from the values, given by the
/// caller, or kept because `EFFOPT_LDL_MATCHING=0`.
pub(super) const VALUE_ORDER: Int = 2;

thread_local! {
    static MATCHING: Cell<Option<bool>> = const { Cell::new(None) };
    static NEMIN: Cell<Option<usize>> = const { Cell::new(None) };
    static NULL_PIVOT: Cell<Option<f64>> = const { Cell::new(None) };
    /// The arrays of this thread's sparse factorizations, kept between `ma27bd_` calls
    /// ([`Scratch`]).
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// What `ma27bd_`'s sparse path keeps between calls on one thread: the matrix sorted into
/// columns and the factorization's work arrays and factors ([`sparse::Workspace`]). Ipopt
/// factorizes a matrix of one structure per iteration; kept, these arrays are allocated at
/// the first factorizations and reused, where allocating and freeing them per call made the
/// kernel fault their pages in again at every call (docs/benchmarks.md). The factors a call
/// makes are copied into the caller's `IW` and `A` before it returns, so no later solve reads
/// anything here; a later factorization reuses the converted pattern ([`Pattern`]) only after
/// comparing it in full with its own. The space (the largest of the thread's factorizations
/// so far) is freed when the thread ends.
#[derive(Default)]
struct Scratch {
    cols: sparse::Columns,
    ws: sparse::Workspace,
    pattern: Pattern,
}

/// The last pattern `ma27bd_`'s sparse path factorized, converted once: Ipopt factorizes
/// matrices of one structure (`IRN`, `ICN` and the order in `IKEEP` unchanged) once or more
/// per iteration, and sorting the entries into columns and mapping them to variables and
/// positions took about a quarter of the library's time on a 2 000-row KKT matrix
/// (docs/benchmarks.md). Kept only for patterns without entries out of range; a call whose
/// `IRN`, `ICN` or order differ from the kept ones (compared in full) converts its own.
#[derive(Default)]
struct Pattern {
    /// The key: `IRN(1:NZ)`, `ICN(1:NZ)`, `IKEEP(1:N)` of the pattern kept (empty: none).
    irn: Vec<Int>,
    icn: Vec<Int>,
    order: Vec<Int>,
    /// Each entry's row and column variable (0-based).
    row: Vec<u32>,
    col: Vec<u32>,
    /// Where each entry's value goes in the columns' values ([`sparse::Columns::fill_pattern`]).
    slot: Vec<usize>,
    /// The variable at each position.
    var_of: Vec<usize>,
    /// The scale of the last matrix and the equilibration's scratch.
    scale: Vec<f64>,
    row_max: Vec<f64>,
}

impl Pattern {
    /// Whether the kept pattern is that of `irn`, `icn` in the order `order`.
    fn holds(&self, irn: &[Int], icn: &[Int], order: &[Int]) -> bool {
        !self.order.is_empty() && self.irn == irn && self.icn == icn && self.order == order
    }

    /// Converts the pattern `irn`, `icn` (every entry in range) in the order `order` (valid)
    /// and lays out `cols` for it.
    fn keep(
        &mut self,
        n: usize,
        irn: &[Int],
        icn: &[Int],
        order: &[Int],
        cols: &mut sparse::Columns,
    ) {
        self.irn.clear();
        self.irn.extend_from_slice(irn);
        self.icn.clear();
        self.icn.extend_from_slice(icn);
        self.order.clear();
        self.order.extend_from_slice(order);
        self.row.clear();
        self.row.extend(irn.iter().map(|&r| (r - 1) as u32));
        self.col.clear();
        self.col.extend(icn.iter().map(|&c| (c - 1) as u32));
        self.var_of.clear();
        self.var_of.resize(n, 0);
        for (var, &p) in order.iter().enumerate() {
            self.var_of[p as usize - 1] = var;
        }
        let pos = |v: u32| order[v as usize] as usize - 1;
        let entries = self
            .row
            .iter()
            .zip(&self.col)
            .map(|(&r, &c)| (pos(r), pos(c)));
        cols.fill_pattern(n, entries, &mut self.slot);
    }

    /// Forgets the kept pattern.
    fn clear(&mut self) {
        self.order.clear();
    }
}

/// Runs `f` with `tol` as the null-pivot tolerance of the factorizations this thread makes
/// on the sparse path (else `EFFOPT_LDL_NULL_PIVOT`, else 0: none; the tests compare it with none).
pub fn with_null_pivot<R>(tol: f64, f: impl FnOnce() -> R) -> R {
    with_override(&NULL_PIVOT, tol, f)
}

/// The null-pivot tolerance in force on the sparse path: [`with_null_pivot`]'s, else the
/// environment variable `EFFOPT_LDL_NULL_PIVOT` (read at each factorization, for
/// measurements), else 0. A pivot of the scaled matrix (entries at most 1 in modulus,
/// `sparse::scaling`) whose modulus is at most this (for a 2 × 2 block, its eigenvalue of
/// least modulus) on a row whose diagonal is zero ([`near_null_pivots`]) makes `ma27bd_`
/// report a rank-deficient matrix (`INFO(1) = 3`, the rank without those pivots in
/// `INFO(2)`), so that Ipopt regularizes (`delta_c`) as for an exactly null pivot. 0 is
/// MA27's own rule (`CNTL(3) = 0`: only exact zeros).
pub(super) fn null_pivot() -> f64 {
    parameter(&NULL_PIVOT, "EFFOPT_LDL_NULL_PIVOT", 0.0_f64).max(0.0)
}

/// Which rows of the matrix (entries `irn`, `icn`, `values`, duplicates summed, entries out
/// of range ignored) have a zero diagonal.
fn zero_diagonal(n: usize, irn: &[Int], icn: &[Int], values: &[f64]) -> Vec<bool> {
    let mut diagonal = vec![0.0_f64; n];
    for ((&r, &c), &v) in irn.iter().zip(icn).zip(values) {
        if r == c && r >= 1 && (r as usize) <= n {
            diagonal[r as usize - 1] += v;
        }
    }
    diagonal.iter().map(|&d| d == 0.0).collect()
}

/// The rank rule of the null-pivot tolerance ([`null_pivot`]): the pivots of `factors` (of the
/// scaled matrix) of modulus at most `tol` (a 2 × 2 block: its eigenvalue of least modulus)
/// that sit on a row whose diagonal in the caller's matrix is zero (`zero_diagonal`, by
/// variable). In an Ipopt KKT matrix those are the constraint rows while Ipopt has not
/// regularized them (`delta_c = 0`): a tiny pivot there is a nearly dependent constraint row,
/// which Ipopt answers by regularizing (`-delta_c` on those rows). A tiny pivot on a row with a
/// diagonal of its own (a variable or slack row, a regularized constraint row) is taken as
/// computed, so that the rule neither fires again on the regularized matrix (Ipopt would then
/// raise `delta_x` over and over) nor on the badly scaled rows of the barrier's last iterations.
fn near_null_pivots(factors: &sparse::Factors, zero_diagonal: &[bool], tol: f64) -> usize {
    use crate::dense::{PIVOT_1X1, PIVOT_2X2_FIRST};
    let (ints, reals) = (&factors.ints, &factors.reals);
    let fronts = ints[0].max(0) as usize;
    let (mut at, mut r, mut count) = (sparse::HEADER, 0usize, 0usize);
    for _ in 0..fronts {
        let (f, p) = (ints[at] as usize, ints[at + 1] as usize);
        let vars = &ints[at + 2..at + 2 + f];
        let kinds = &ints[at + 2 + f..at + 2 + f + p];
        // Offset of pivot column c in `reals`: the columns before it hold rows k..f, k < c.
        let col = |c: usize| r + c * f - c * c.saturating_sub(1) / 2;
        let o = col(p);
        let zero = |c: usize| zero_diagonal[vars[c] as usize];
        for c in 0..p {
            match kinds[c] {
                PIVOT_1X1 if zero(c) && reals[col(c)].abs() <= tol => count += 1,
                PIVOT_2X2_FIRST if c + 1 < p && (zero(c) || zero(c + 1)) => {
                    let (d11, d21, d22) = (reals[col(c)], reals[col(c) + 1], reals[col(c + 1)]);
                    let det = d11 * d22 - d21 * d21;
                    let half = 0.5 * (d11 + d22);
                    let largest = half.abs() + (half * half - det).max(0.0).sqrt();
                    if det.abs() <= tol * largest {
                        count += 1;
                    }
                }
                _ => {}
            }
        }
        r = o;
        at += 2 + f + p;
    }
    count
}

/// Runs `f` with `nemin` in place of [`sparse::NEMIN`] for the analyses this thread makes (the
/// tests compare amalgamated and fundamental supernodes).
pub fn with_nemin<R>(nemin: usize, f: impl FnOnce() -> R) -> R {
    with_override(&NEMIN, nemin, f)
}

/// The amalgamation parameter in force: [`with_nemin`]'s, else the environment variable
/// `EFFOPT_LDL_NEMIN` (read at each analysis, for measurements; 1 keeps the fundamental
/// supernodes), else [`sparse::NEMIN`].
fn nemin() -> usize {
    parameter(&NEMIN, "EFFOPT_LDL_NEMIN", sparse::NEMIN)
}

/// Runs `f` with the order from the values on (`true`) or off for the analyses this thread
/// makes, whatever `EFFOPT_LDL_MATCHING` says (the tests compare both orders).
pub fn with_matching<R>(on: bool, f: impl FnOnce() -> R) -> R {
    with_override(&MATCHING, on, f)
}

/// Whether the analysis leaves the order to [`refine_order`]: [`with_matching`]'s choice, else
/// only when the environment variable `EFFOPT_LDL_MATCHING` is `1` (read at each analysis).
/// Off by default: measured on the square slide (docs/benchmarks.md), once the matrix is
/// scaled the pattern's order delays fewer pivots over a whole solve than an order fixed from
/// the values of its first matrix.
pub(super) fn matching_enabled() -> bool {
    MATCHING
        .with(Cell::get)
        .unwrap_or_else(|| std::env::var("EFFOPT_LDL_MATCHING").is_ok_and(|v| v == "1"))
}

/// Computes the tree and supernodes of the pattern (`ap`, `ai`: full symmetric CSC of the
/// variables, no diagonal) in the order `IKEEP(:,1)`, with the pairs `joined` (by position;
/// may be empty), and keeps them in `IKEEP(:,2)` (parent position + 1, 0 for a root) and
/// `IKEEP(:,3)` (1 where a supernode starts; `IKEEP(1,3) = mark` marks the sparse path).
pub(super) fn write_analysis(
    n: usize,
    ap: &[usize],
    ai: &[usize],
    ikeep: &mut [Int],
    joined: &[bool],
    mark: Int,
) -> sparse::Analysis {
    let mut adj = vec![Vec::new(); n];
    for v in 0..n {
        let pv = ikeep[v] as usize - 1;
        adj[pv].extend(ai[ap[v]..ap[v + 1]].iter().map(|&w| ikeep[w] as usize - 1));
    }
    let an = sparse::analyse(&adj, joined, nemin());
    for k in 0..n {
        ikeep[n + k] = if an.parent[k] == sparse::NONE {
            0
        } else {
            to_int(an.parent[k] + 1)
        };
        ikeep[2 * n + k] = Int::from(an.starts[k]);
    }
    ikeep[2 * n] = mark;
    an
}

/// Replaces the pattern's order in `IKEEP` by [`ordering::matched_order`] of the values in
/// `A(1:NZ)` and its analysis, marked final: Ipopt calls `ma27ad_` once per structure and
/// `ma27bd_` for each matrix of that structure, so the order chosen at the first matrix is
/// kept for the later ones (whose pivots the threshold tests still check). Nothing is done
/// when `LA < NZ` (`ma27bd_` then reports `-4`).
///
/// # Safety
/// As `ma27bd_`: `IRN`, `ICN` of `NZ`, `A` of `LA`; `ikeep` is `IKEEP(1:3N)`.
pub(super) unsafe fn refine_order(
    n: usize,
    nz: usize,
    irn: *const Int,
    icn: *const Int,
    a: *const f64,
    la: Int,
    ikeep: &mut [Int],
) {
    if (la.max(0) as usize) < nz {
        return;
    }
    // SAFETY: IRN, ICN and A(1:NZ) of NZ (LA >= NZ checked), the caller's contract.
    let (irn, icn, values) = unsafe {
        (
            slice::from_raw_parts(irn, nz),
            slice::from_raw_parts(icn, nz),
            slice::from_raw_parts(a, nz),
        )
    };
    let ok = |v: Int| v >= 1 && (v as usize) <= n;
    let entries = irn
        .iter()
        .zip(icn)
        .zip(values)
        .filter(|((&r, &c), _)| ok(r) && ok(c))
        .map(|((&r, &c), &v)| (r as usize - 1, c as usize - 1, v));
    let g = ordering::Graph::new(n, entries);
    let mate = ordering::match_small_diagonals(&g);
    let order = ordering::matched_order(&g, &mate);
    for (v, &p) in order.position.iter().enumerate() {
        ikeep[v] = to_int(p + 1);
    }
    write_analysis(n, &g.start, &g.neighbour, ikeep, &order.joined, VALUE_ORDER);
    crate::counters::order();
}

/// The analysis `ma27ad_` kept in `IKEEP(:,2:3)` for the sparse path, or `None` for the dense
/// path or when it is not well formed.
pub(super) fn sparse_analysis(n: usize, ikeep: &[Int]) -> Option<sparse::Analysis> {
    if ikeep[2 * n] != PATTERN_ORDER && ikeep[2 * n] != VALUE_ORDER {
        return None;
    }
    let mut parent = Vec::with_capacity(n);
    for (k, &p) in ikeep[n..2 * n].iter().enumerate() {
        match p {
            0 => parent.push(sparse::NONE),
            p if p as usize > k + 1 && p as usize <= n => parent.push(p as usize - 1),
            _ => return None,
        }
    }
    let mut starts: Vec<bool> = ikeep[2 * n..3 * n].iter().map(|&s| s == 1).collect();
    starts[0] = true;
    Some(sparse::Analysis {
        parent,
        starts,
        reals: 0,
        ints: 0,
        max_front: 0,
        ops: 0.0,
    })
}

/// `ma27bd_` on the sparse path: factorizes into new arrays, then copies them into `IW` and
/// `A(NZ+1:)` when they fit, else `INFO(1) = -3` / `-4` with the size needed in `INFO(2)`.
///
/// `delays` gets the delayed pivots and the largest front (zeros when nothing was factorized).
///
/// # Safety
/// As `ma27bd_`; `ikeep` is `IKEEP(1:3N)` and `an` what [`sparse_analysis`] read from it.
#[allow(clippy::too_many_arguments)]
pub(super) unsafe fn factorize_sparse(
    n: usize,
    nz: usize,
    irn: *const Int,
    icn: *const Int,
    a: *mut f64,
    la: Int,
    iw: *mut Int,
    liw: Int,
    ikeep: &[Int],
    an: &sparse::Analysis,
    maxfrt: *mut Int,
    cntl: *const f64,
    info: &mut [Int],
    delays: &mut (usize, usize),
) {
    if !valid_order(n, &ikeep[..n]) {
        info[0] = BAD_HANDLE;
        return;
    }
    if (la.max(0) as usize) < nz {
        info[0] = -4;
        info[1] = to_int(nz);
        return;
    }
    // SAFETY: IRN, ICN and A(1:NZ) of NZ (LA >= NZ checked), CNTL of 5, the caller's contract.
    let (irn, icn, values, cntl) = unsafe {
        (
            slice::from_raw_parts(irn, nz),
            slice::from_raw_parts(icn, nz),
            slice::from_raw_parts(a, nz),
            slice::from_raw_parts(cntl, 5),
        )
    };
    // MA27's threshold u = CNTL(1) (Ipopt's `ma27_pivtol`: its default 1e-8, or 1e-4 as effopt
    // sets it), capped at 0.5 as in MA27 and kept above 0 so that a null pivot never passes.
    let u = cntl[0].clamp(f64::EPSILON, 0.5);
    let zero_tol = cntl[2].max(0.0);
    let order = &ikeep[..n];
    let mut run = |scratch: &mut Scratch| {
        let Scratch { cols, ws, pattern } = scratch;
        let ok = |v: Int| v >= 1 && (v as usize) <= n;
        if !pattern.holds(irn, icn, order) {
            pattern.clear();
            if irn.iter().zip(icn).all(|(&r, &c)| ok(r) && ok(c)) {
                pattern.keep(n, irn, icn, order, cols);
            }
        }
        let fresh_scale;
        let (scale, var_of, out_of_range): (&[f64], &[usize], usize) = if pattern
            .holds(irn, icn, order)
        {
            // The kept pattern: the same scale and columns as below, from plain arrays.
            let Pattern {
                row,
                col,
                slot,
                var_of,
                scale,
                row_max,
                ..
            } = pattern;
            sparse::scaling::equilibrate_into(n, row, col, values, scale, row_max);
            for (((&at, &r), &c), &v) in slot.iter().zip(row.iter()).zip(col.iter()).zip(values) {
                cols.value[at] = v * scale[r as usize] * scale[c as usize];
            }
            (scale, var_of, 0)
        } else {
            let pos = |v: Int| ikeep[v as usize - 1] as usize - 1;
            let in_range = irn
                .iter()
                .zip(icn)
                .zip(values)
                .filter(|((&r, &c), _)| ok(r) && ok(c))
                .map(|((&r, &c), &v)| (r as usize - 1, c as usize - 1, v));
            // The matrix factorized is S M S (sparse::scaling); the scale is kept after the factors.
            fresh_scale = sparse::scaling::equilibrate(n, in_range.clone());
            let scale = &fresh_scale;
            let entries = in_range.map(|(r, c, v)| {
                (
                    pos(r as Int + 1),
                    pos(c as Int + 1),
                    v * scale[r] * scale[c],
                )
            });
            cols.fill(n, entries);
            let out_of_range = irn
                .iter()
                .zip(icn)
                .filter(|(&r, &c)| !ok(r) || !ok(c))
                .count();
            pattern.var_of.clear();
            pattern.var_of.resize(n, 0);
            for (var, &p) in order.iter().enumerate() {
                pattern.var_of[p as usize - 1] = var;
            }
            (scale, &pattern.var_of, out_of_range)
        };
        let stored = sparse::factorize_in(ws, cols, an, var_of, u, zero_tol, 0.0);
        // SAFETY: forwarded from this function's contract (`ws` is not the caller's).
        unsafe {
            finish(
                n,
                nz,
                irn,
                icn,
                values,
                a,
                la,
                iw,
                liw,
                scale,
                out_of_range,
                maxfrt,
                info,
                delays,
                stored.map(|inertia| (ws.factors(), inertia)),
            )
        }
    };
    SCRATCH.with(|scratch| match scratch.try_borrow_mut() {
        Ok(mut scratch) => run(&mut scratch),
        // Not reached (nothing here calls back into ma27bd_); a fresh workspace then.
        Err(_) => run(&mut Scratch::default()),
    })
}

/// The end of [`factorize_sparse`]: the rank rule, then the factors (of the matrix scaled by
/// `scale`) copied into `IW` and `A(NZ+1:)` when they fit, else `INFO(1) = -3` / `-4` with the
/// size needed in `INFO(2)`; `INFO(1) = STOPPED` when the factorization stopped.
///
/// # Safety
/// As `ma27bd_`; `values` is `A(1:NZ)`, read before `A(NZ+1:)` is written.
#[allow(clippy::too_many_arguments)]
unsafe fn finish(
    n: usize,
    nz: usize,
    irn: &[Int],
    icn: &[Int],
    values: &[f64],
    a: *mut f64,
    la: Int,
    iw: *mut Int,
    liw: Int,
    scale: &[f64],
    out_of_range: usize,
    maxfrt: *mut Int,
    info: &mut [Int],
    delays: &mut (usize, usize),
    stored: Result<(&sparse::Factors, sparse::Inertia), crate::stop::Stopped>,
) {
    let Ok((factors, mut inertia)) = stored else {
        info[0] = crate::stop::STOPPED;
        return;
    };
    let tol = null_pivot();
    if tol > 0.0 {
        inertia.near_null = near_null_pivots(factors, &zero_diagonal(n, irn, icn, values), tol);
    }
    *delays = (inertia.delayed, inertia.max_front);
    let (need_iw, need_a) = (HEADER + factors.ints.len(), nz + factors.reals.len() + n);
    if (liw.max(0) as usize) < need_iw {
        info[0] = -3;
        info[1] = to_int(need_iw);
        return;
    }
    if (la as usize) < need_a {
        info[0] = -4;
        info[1] = to_int(need_a);
        return;
    }
    // SAFETY: IW of LIW >= need_iw and A(NZ+1:LA) of at least the factors' length, checked
    // above; A(NZ+1:) does not overlap the values read above.
    let (iw, stored) = unsafe {
        (
            slice::from_raw_parts_mut(iw, need_iw),
            slice::from_raw_parts_mut(a.add(nz), factors.reals.len() + n),
        )
    };
    let (stored, stored_scale) = stored.split_at_mut(factors.reals.len());
    stored.copy_from_slice(&factors.reals);
    stored_scale.copy_from_slice(scale);
    let rank = n - inertia.zero - inertia.near_null;
    iw[..HEADER].copy_from_slice(&[
        MAGIC_SPARSE,
        to_int(n),
        to_int(nz),
        to_int(rank),
        to_int(inertia.negative),
    ]);
    iw[HEADER..].copy_from_slice(&factors.ints);
    // SAFETY: a scalar, the caller's contract.
    unsafe { *maxfrt = to_int(inertia.max_front) };
    if rank < n {
        info[0] = 3;
        info[1] = to_int(rank);
    } else if out_of_range > 0 {
        info[0] = 1;
        info[1] = to_int(out_of_range);
    }
    info[13] = to_int(inertia.two_by_two);
    info[14] = to_int(inertia.negative);
    // Not an MA27 field (MA27 leaves INFO(16:20) unused): the delayed pivots.
    info[15] = to_int(inertia.delayed);
}
