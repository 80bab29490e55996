//! MA27's four routines with the semantics Ipopt 3.11's `Ma27TSolverInterface` relies on, over
//! [`crate::dense`]. Written from the HSL MA27 specification (the argument lists, `ICNTL`,
//! `CNTL` and `INFO`) and from how `IpMa27TSolverInterface.cpp` uses them:
//!
//! - `ma27id_` once: defaults, after which Ipopt turns printing off and sets `CNTL(1)`;
//! - `ma27ad_` once per structure, with `IFLAG = 0`: it keeps `IKEEP`, `NSTEPS`, and sizes its
//!   arrays from `INFO(5)` (`NRLNEC`, reals) and `INFO(6)` (`NIRNEC`, integers) times its
//!   `ma27_la_init_factor` / `ma27_liw_init_factor`;
//! - `ma27bd_` once per matrix, the values in `A(1:NZ)`: `INFO(1) = -3` (`IW` too small) or
//!   `-4` (`A` too small) with the size needed in `INFO(2)` make it grow that array and call
//!   again with the values restored; `INFO(1) = 3` (rank deficient, rank in `INFO(2)`) makes it
//!   report a singular matrix; `INFO(15)` is the number of negative eigenvalues it checks the
//!   inertia with; `MAXFRT` sizes the work array it passes to `ma27cd_`;
//! - `ma27cd_` for each right-hand side, with `A` and `IW` as `ma27bd_` left them, and its
//!   `CNTL` array where MA27's `INFO` goes (so only `INFO(1)` may be written there).
//!
//! # Where the factors live
//! As in MA27, in Ipopt's own arrays: `A(NZ+1 : NZ+n(n+1)/2)` holds the packed factors and `IW`
//! a header, the pivot order and the pivot kinds. Nothing a later call reads is kept across
//! calls, so nothing leaks when Ipopt frees or grows its arrays, and a new `ma27bd_` call simply
//! overwrites them. The sparse path keeps, per thread, its scratch arrays and the last pattern
//! it converted (`sparse_path`'s workspace): a factorization per iteration neither allocates
//! them again nor redoes the conversion of an unchanged pattern, which is compared in full at
//! each call, so the results are those of a fresh thread.
//!
//! # What differs from MA27
//! - The factorization is one dense front in a fill-reducing order (AMD) whose updates skip zero
//!   multipliers; space is n(n+1)/2 reals whatever the sparsity, so it suits small systems.
//! - Pivots follow Bunch–Kaufman's rule with its fixed `α`: `CNTL(1)` (MA27's threshold `u`,
//!   which Ipopt raises when it asks for more accuracy) is read but does not loosen the rule.
//! - The definite case (`CNTL(1) <= 0`, `INFO(1) = -5, -6, 2`) is not implemented: such a call
//!   still pivots as for an indefinite matrix.
//! - `INFO(1) = -8` (not an MA27 code) reports `IKEEP` or `IW` not holding this routine's data.
//! - `INFO(1) = -9` ([`crate::stop::STOPPED`], not an MA27 code): a sparse factorization
//!   abandoned because the caller's stop hook asked (Ipopt takes it as a fatal error).
//! - Above [`DENSE_MAX_ROWS`] rows the sparse path ([`crate::sparse`]) factorizes the matrix
//!   scaled by a symmetric equilibration (the inertia is the same), writes the delayed pivots
//!   in `INFO(16)`, and, only with `EFFOPT_LDL_MATCHING=1`, rewrites `IKEEP` at the first
//!   `ma27bd_` after the analysis with an order computed from the values (MA27 leaves `IKEEP`
//!   unchanged; Ipopt owns the array and does not read it).

use std::cell::Cell;
use std::slice;

use crate::dense::{self, Inertia};
use crate::sparse;

mod sparse_path;
use sparse_path::{
    factorize_sparse, matching_enabled, refine_order, sparse_analysis, write_analysis,
    PATTERN_ORDER, VALUE_ORDER,
};
pub use sparse_path::{with_matching, with_nemin, with_null_pivot};

/// Largest order the dense path factorizes; larger systems take [`crate::sparse`]. The dense
/// path measured 2.8x faster than MUMPS per iteration at 184 rows and 25x slower at 1982,
/// where the sparse path measured 1.7-2.1x faster than MUMPS (docs/benchmarks.md); the
/// crossover between the two paths was not measured more finely than that.
pub const DENSE_MAX_ROWS: usize = 300;

thread_local! {
    static DENSE_MAX: Cell<Option<usize>> = const { Cell::new(None) };
}

/// Runs `f` with `dense_max` in place of [`DENSE_MAX_ROWS`] for the analyses this thread
/// makes (the tests use it to force either path).
pub fn with_dense_max<R>(dense_max: usize, f: impl FnOnce() -> R) -> R {
    with_override(&DENSE_MAX, dense_max, f)
}

/// Runs `f` with `value` in `cell`, this thread's override of a tuning parameter, and puts
/// the previous override back afterwards.
pub(super) fn with_override<T: Copy + 'static, R>(
    cell: &'static std::thread::LocalKey<Cell<Option<T>>>,
    value: T,
    f: impl FnOnce() -> R,
) -> R {
    let before = cell.with(|c| c.replace(Some(value)));
    let out = f();
    cell.with(|c| c.set(before));
    out
}

/// A tuning parameter in force: this thread's override in `cell`, else the environment
/// variable `var` when it parses (read at each call, for measurements), else `default`.
pub(super) fn parameter<T: Copy + std::str::FromStr + 'static>(
    cell: &'static std::thread::LocalKey<Cell<Option<T>>>,
    var: &str,
    default: T,
) -> T {
    cell.with(Cell::get).unwrap_or_else(|| {
        std::env::var(var)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    })
}

/// The size threshold in force: [`with_dense_max`]'s, else the environment variable
/// `EFFOPT_LDL_DENSE_MAX` (for measuring both paths in a process that loads the library),
/// else [`DENSE_MAX_ROWS`].
fn dense_max() -> usize {
    parameter(&DENSE_MAX, "EFFOPT_LDL_DENSE_MAX", DENSE_MAX_ROWS)
}

/// Integer type of the Fortran interface (`ipfint`, a C `int` in Debian's build).
pub type Int = i32;

/// First word of `IW` after a successful `ma27bd_` on the dense path.
const MAGIC: Int = 0x4C44_4C31;
/// First word of `IW` after a successful `ma27bd_` on the sparse path.
const MAGIC_SPARSE: Int = 0x4C44_4C32;
/// Header words in `IW`: magic, n, offset of the factors in `A`, rank, negative eigenvalues.
const HEADER: usize = 5;
/// `INFO(1)` when `IKEEP` or `IW` do not hold this library's data (not an MA27 code).
pub const BAD_HANDLE: Int = -8;

/// Reals `ma27bd_` needs in `A` for `n` rows and `nz` entries.
pub fn la_needed(n: usize, nz: usize) -> usize {
    nz + dense::packed_len(n)
}

/// Integers `ma27bd_` needs in `IW` for `n` rows.
pub fn liw_needed(n: usize) -> usize {
    HEADER + 2 * n
}

fn to_int(v: usize) -> Int {
    Int::try_from(v).unwrap_or(Int::MAX)
}

/// MA27ID: default `ICNTL(1:30)` and `CNTL(1:5)`. `ICNTL(1)`, `ICNTL(2)` are the error and
/// diagnostic streams (6), `ICNTL(3)` the print level (0: this library never prints anyway);
/// `CNTL(1) = 0.1` is the pivot threshold `u`, `CNTL(2) = 1.0` the node amalgamation ratio,
/// `CNTL(3) = 0.0` the modulus at or below which a pivot is taken as zero.
///
/// # Safety
/// `icntl` must point to 30 integers and `cntl` to 5 reals.
#[no_mangle]
pub unsafe extern "C" fn ma27id_(icntl: *mut Int, cntl: *mut f64) {
    // SAFETY: sizes as the MA27 specification fixes them, the caller's contract.
    let (icntl, cntl) = unsafe {
        (
            slice::from_raw_parts_mut(icntl, 30),
            slice::from_raw_parts_mut(cntl, 5),
        )
    };
    icntl.fill(0);
    icntl[0] = 6;
    icntl[1] = 6;
    cntl.fill(0.0);
    cntl[0] = 0.1;
    cntl[1] = 1.0;
}

/// The pattern of the entries in range, as a full symmetric CSC without the diagonal, sorted,
/// duplicates removed (what AMD takes); and the count of entries out of range.
fn pattern(n: usize, irn: &[Int], icn: &[Int]) -> (Vec<usize>, Vec<usize>, usize) {
    let mut pairs = Vec::with_capacity(2 * irn.len());
    let mut out_of_range = 0;
    for (&r, &c) in irn.iter().zip(icn) {
        let ok = |v: Int| v >= 1 && (v as usize) <= n;
        if !ok(r) || !ok(c) {
            out_of_range += 1;
            continue;
        }
        let (r, c) = (r as usize - 1, c as usize - 1);
        if r != c {
            pairs.push((c, r));
            pairs.push((r, c));
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut ap = vec![0usize; n + 1];
    for &(c, _) in &pairs {
        ap[c + 1] += 1;
    }
    for j in 0..n {
        ap[j + 1] += ap[j];
    }
    let ai = pairs.into_iter().map(|(_, r)| r).collect();
    (ap, ai, out_of_range)
}

/// MA27AD: analysis. Chooses a pivot order (AMD on the pattern) unless `IFLAG = 1` on entry
/// says `IKEEP(:,1)` already holds one, and returns it in `IKEEP(I,1)` = position of variable
/// `I`; `NSTEPS = 1` (one front); `INFO(3..10)` the space `ma27bd_` will need; `OPS` its
/// operation count bound. `INFO(1) = -1` for `N < 1`, `-2` for `NZ < 0`, `1` (a warning) with
/// the count in `INFO(2)` when entries are out of range: they are ignored, as in MA27.
///
/// # Safety
/// Array arguments must have the sizes of the MA27 specification: `IRN`, `ICN` of `NZ`,
/// `IKEEP` of `3N`, `INFO` of 20, `ICNTL` 30, `CNTL` 5 (`IW`, `IW1` are not touched).
#[no_mangle]
pub unsafe extern "C" fn ma27ad_(
    n: *const Int,
    nz: *const Int,
    irn: *const Int,
    icn: *const Int,
    _iw: *mut Int,
    _liw: *const Int,
    ikeep: *mut Int,
    _iw1: *mut Int,
    nsteps: *mut Int,
    iflag: *const Int,
    _icntl: *const Int,
    _cntl: *const f64,
    info: *mut Int,
    ops: *mut f64,
) {
    // SAFETY: scalars and INFO as the specification fixes them.
    let info = unsafe { slice::from_raw_parts_mut(info, 20) };
    info.fill(0);
    let (n, nz) = unsafe { (*n, *nz) };
    let Some((n, nz)) = order_and_entries(info, n, nz) else {
        return;
    };
    // SAFETY: IRN, ICN of NZ and IKEEP of 3N integers, the caller's contract.
    let (irn, icn, ikeep) = unsafe {
        (
            slice::from_raw_parts(irn, nz),
            slice::from_raw_parts(icn, nz),
            slice::from_raw_parts_mut(ikeep, 3 * n),
        )
    };
    let (ap, ai, out_of_range) = pattern(n, irn, icn);
    let given = unsafe { *iflag } == 1 && valid_order(n, &ikeep[..n]);
    if !given {
        let order = amd::order(n, &ap, &ai, &amd::Control::default())
            .map(|(p, _, _)| p)
            .unwrap_or_else(|_| (0..n).collect());
        for (pos, &var) in order.iter().enumerate() {
            ikeep[var] = to_int(pos + 1);
        }
    }
    ikeep[n..].fill(0);
    let (mut la, mut liw, mut nrladu, mut count) = (
        la_needed(n, nz),
        liw_needed(n),
        dense::packed_len(n),
        (n as f64).powi(3) / 3.0,
    );
    if n > dense_max() {
        // The sparse path: the tree and supernodes of the ordered pattern, kept in IKEEP(:,2:3).
        // With EFFOPT_LDL_MATCHING=1 an order of ours is replaced at the first factorization by
        // one that uses the values (sparse_path::refine_order); a given one is always kept.
        let refine = !given && matching_enabled();
        let mark = if refine { PATTERN_ORDER } else { VALUE_ORDER };
        let an = write_analysis(n, &ap, &ai, ikeep, &[], mark);
        // The factors and the scale (sparse_path::factorize_sparse).
        la = nz + an.reals + n;
        liw = HEADER + an.ints;
        nrladu = an.reals + n;
        count = an.ops;
    }
    // SAFETY: scalars, the caller's contract.
    unsafe {
        *nsteps = 1;
        *ops = count;
    }
    if out_of_range > 0 {
        info[0] = 1;
        info[1] = to_int(out_of_range);
    }
    let (la, liw) = (to_int(la), to_int(liw));
    // NRLTOT, NIRTOT, NRLNEC, NIRNEC, NRLADU, NIRADU, NRLBDU, NIRBDU.
    info[2..10].copy_from_slice(&[la, liw, la, liw, to_int(nrladu), liw, 0, 0]);
}

/// Whether `pos` (1-based positions) is a permutation of `1..=n`.
fn valid_order(n: usize, pos: &[Int]) -> bool {
    let mut seen = vec![false; n];
    pos.iter().all(|&p| {
        let ok = p >= 1 && (p as usize) <= n && !seen[p as usize - 1];
        if ok {
            seen[p as usize - 1] = true;
        }
        ok
    })
}

/// MA27BD: factorization of the matrix whose entries `A(1:NZ)` sit at `(IRN, ICN)` (either
/// triangle; duplicates summed; out of range ignored with `INFO(1) = 1`), in the order
/// `IKEEP(:,1)` from `ma27ad_`. On success `INFO(1) = 0`, or `3` with the rank in `INFO(2)`
/// when some pivot was zero (modulus at most `CNTL(3)`); `INFO(14)` the 2 × 2 pivots, `INFO(15)`
/// the negative eigenvalues; `MAXFRT = N`. `INFO(1) = -3` / `-4` with the size needed in
/// `INFO(2)` when `LIW` / `LA` is too small; then `A` and `IW` are untouched.
///
/// # Safety
/// Sizes of the MA27 specification: `IRN`, `ICN` of `NZ`, `A` of `LA`, `IW` of `LIW`, `IKEEP`
/// of `3N`, `INFO` of 20, `CNTL` of 5; `IKEEP` as `ma27ad_` left it.
#[no_mangle]
pub unsafe extern "C" fn ma27bd_(
    n: *const Int,
    nz: *const Int,
    irn: *const Int,
    icn: *const Int,
    a: *mut f64,
    la: *const Int,
    iw: *mut Int,
    liw: *const Int,
    ikeep: *mut Int,
    _nsteps: *const Int,
    maxfrt: *mut Int,
    _iw1: *mut Int,
    _icntl: *const Int,
    cntl: *const f64,
    info: *mut Int,
) {
    // SAFETY: INFO of 20, scalars, the caller's contract.
    let info = unsafe { slice::from_raw_parts_mut(info, 20) };
    info.fill(0);
    let (n, nz, la, liw) = unsafe { (*n, *nz, *la, *liw) };
    let Some((n, nz)) = order_and_entries(info, n, nz) else {
        return;
    };
    let started = std::time::Instant::now();
    // SAFETY: IKEEP of 3N, the caller's contract.
    let ikeep_all = unsafe { slice::from_raw_parts_mut(ikeep, 3 * n) };
    if ikeep_all[2 * n] == PATTERN_ORDER && valid_order(n, &ikeep_all[..n]) {
        // SAFETY: IRN, ICN of NZ and A of LA, the caller's contract.
        unsafe { refine_order(n, nz, irn, icn, a, la, ikeep_all) };
    }
    let ikeep_all: &[Int] = ikeep_all;
    if let Some(an) = sparse_analysis(n, ikeep_all) {
        let mut delays = (0, 0);
        // SAFETY: the caller's arrays with their sizes, handed on unchanged.
        unsafe {
            factorize_sparse(
                n,
                nz,
                irn,
                icn,
                a,
                la,
                iw,
                liw,
                ikeep_all,
                &an,
                maxfrt,
                cntl,
                info,
                &mut delays,
            )
        };
        let nanos = started.elapsed().as_nanos() as u64;
        crate::counters::sparse(n, nanos, delays.0, delays.1);
        return;
    }
    if (liw.max(0) as usize) < liw_needed(n) {
        info[0] = -3;
        info[1] = to_int(liw_needed(n));
        return;
    }
    if (la.max(0) as usize) < la_needed(n, nz) {
        info[0] = -4;
        info[1] = to_int(la_needed(n, nz));
        return;
    }
    // SAFETY: sizes checked above against the caller's LA and LIW; IRN, ICN of NZ and IKEEP of
    // 3N, CNTL of 5, the caller's contract.
    let (irn, icn, a, iw, ikeep, zero_tol) = unsafe {
        (
            slice::from_raw_parts(irn, nz),
            slice::from_raw_parts(icn, nz),
            slice::from_raw_parts_mut(a, la as usize),
            slice::from_raw_parts_mut(iw, liw as usize),
            &ikeep_all[..n],
            (*cntl.add(2)).max(0.0),
        )
    };
    if !valid_order(n, ikeep) {
        info[0] = BAD_HANDLE;
        return;
    }
    let (values, factors) = a.split_at_mut(nz);
    let factors = &mut factors[..dense::packed_len(n)];
    factors.fill(0.0);
    let mut out_of_range = 0;
    for ((&r, &c), &v) in irn.iter().zip(icn).zip(values.iter()) {
        let ok = |v: Int| v >= 1 && (v as usize) <= n;
        if !ok(r) || !ok(c) {
            out_of_range += 1;
            continue;
        }
        let (i, j) = (
            ikeep[r as usize - 1] as usize - 1,
            ikeep[c as usize - 1] as usize - 1,
        );
        factors[dense::at(n, i.max(j), i.min(j))] += v;
    }
    let mut perm = vec![0usize; n];
    for (var, &pos) in ikeep.iter().enumerate() {
        perm[pos as usize - 1] = var;
    }
    let mut kind = vec![0i32; n];
    let Inertia {
        negative,
        zero,
        two_by_two,
    } = dense::factorize(
        factors,
        n,
        &mut perm,
        &mut kind,
        zero_tol,
        &mut Vec::with_capacity(n),
    );
    crate::counters::dense(n, started.elapsed().as_nanos() as u64);
    let rank = n - zero;
    iw[..HEADER].copy_from_slice(&[MAGIC, to_int(n), to_int(nz), to_int(rank), to_int(negative)]);
    for (k, &p) in perm.iter().enumerate() {
        iw[HEADER + k] = to_int(p);
    }
    iw[HEADER + n..HEADER + 2 * n].copy_from_slice(&kind);
    // SAFETY: a scalar, the caller's contract.
    unsafe { *maxfrt = to_int(n) };
    if zero > 0 {
        info[0] = 3;
        info[1] = to_int(rank);
    } else if out_of_range > 0 {
        info[0] = 1;
        info[1] = to_int(out_of_range);
    }
    info[13] = to_int(two_by_two);
    info[14] = to_int(negative);
}

/// MA27CD: solves with the factors `ma27bd_` left in `A` and `IW`, the right-hand side in `RHS`
/// overwritten by the solution. `W` (of `MAXFRT = N` reals) is the work vector. `INFO(1) = 0`,
/// or `-8` and `RHS` untouched when `IW` holds no factorization of order `N` or `A` is too
/// short; no other entry of `INFO` is touched (see the body: Ipopt passes `CNTL` there).
///
/// # Safety
/// Sizes of the MA27 specification: `A` of `LA`, `IW` of `LIW`, `W` of `MAXFRT`, `RHS` of `N`,
/// `INFO` of at least one integer; `A` and `IW` as `ma27bd_` left them.
#[no_mangle]
pub unsafe extern "C" fn ma27cd_(
    n: *const Int,
    a: *const f64,
    la: *const Int,
    iw: *const Int,
    liw: *const Int,
    w: *mut f64,
    maxfrt: *const Int,
    rhs: *mut f64,
    _iw1: *mut Int,
    _nsteps: *const Int,
    _icntl: *const Int,
    info: *mut Int,
) {
    // Only INFO(1) is ever written here: Ipopt 3.11 passes its 5-real CNTL array as this
    // routine's INFO (its prototype ends `ICNTL, CNTL`), and resets CNTL(1) before each
    // ma27bd_ call; writing more than INFO(1) would overwrite the interface's own fields.
    let set_info = |v: Int| {
        // SAFETY: INFO has at least one integer, the caller's contract.
        unsafe { *info = v };
    };
    // SAFETY: scalars, the caller's contract.
    let (n, la, liw, maxfrt) = unsafe { (*n, *la, *liw, *maxfrt) };
    if n < 1 || (liw.max(0) as usize) < liw_needed(n as usize) {
        set_info(BAD_HANDLE);
        return;
    }
    let n = n as usize;
    // SAFETY: IW of LIW >= 5 + 2N (checked above), the caller's contract.
    if unsafe { *iw } == MAGIC_SPARSE {
        // SAFETY: IW of LIW, A of LA, RHS of N, the caller's contract.
        let (iw, rhs) = unsafe {
            (
                slice::from_raw_parts(iw, liw as usize),
                slice::from_raw_parts_mut(rhs, n),
            )
        };
        let (offset, ints) = (iw[2].max(0) as usize, &iw[HEADER..]);
        let reals = ints.get(1).map_or(0, |&r| r.max(0) as usize);
        if iw[1] as usize != n || (la.max(0) as usize) < offset + reals + n {
            set_info(BAD_HANDLE);
            return;
        }
        // SAFETY: A(OFFSET+1 : OFFSET+REALS+N) lies within LA, checked above.
        let (reals, scale) = unsafe {
            (
                slice::from_raw_parts(a.add(offset), reals),
                slice::from_raw_parts(a.add(offset + reals), n),
            )
        };
        // The factors are of S M S: M x = b is (S M S) (S⁻¹ x) = S b.
        let mut x: Vec<f64> = rhs.iter().zip(scale).map(|(b, s)| b * s).collect();
        match sparse::solve(ints, reals, &mut x) {
            Ok(()) => {
                for ((r, y), s) in rhs.iter_mut().zip(&x).zip(scale) {
                    *r = y * s;
                }
                set_info(0);
            }
            Err(_) => set_info(BAD_HANDLE),
        }
        return;
    }
    // SAFETY: IW of LIW, checked to hold at least the header and 2N words.
    let iw = unsafe { slice::from_raw_parts(iw, liw_needed(n)) };
    let offset = iw[2].max(0) as usize;
    if iw[0] != MAGIC || iw[1] as usize != n || (la.max(0) as usize) < la_needed(n, offset) {
        set_info(BAD_HANDLE);
        return;
    }
    // SAFETY: A of LA (checked to cover the factors), RHS of N, the caller's contract.
    let (a, rhs) = unsafe {
        (
            slice::from_raw_parts(a.add(offset), dense::packed_len(n)),
            slice::from_raw_parts_mut(rhs, n),
        )
    };
    let perm = &iw[HEADER..HEADER + n];
    let kind = &iw[HEADER + n..HEADER + 2 * n];
    let kinds_ok = (0..n).all(|k| match kind[k] {
        dense::PIVOT_2X2_FIRST => kind.get(k + 1) == Some(&dense::PIVOT_2X2_SECOND),
        dense::PIVOT_2X2_SECOND => k > 0 && kind[k - 1] == dense::PIVOT_2X2_FIRST,
        dense::PIVOT_1X1 | dense::PIVOT_ZERO => true,
        _ => false,
    });
    if !kinds_ok || perm.iter().any(|&p| p < 0 || p as usize >= n) {
        set_info(BAD_HANDLE);
        return;
    }
    let mut own = Vec::new();
    let y: &mut [f64] = if maxfrt >= 0 && maxfrt as usize >= n && !w.is_null() {
        // SAFETY: W of MAXFRT >= N reals, the caller's contract.
        unsafe { slice::from_raw_parts_mut(w, n) }
    } else {
        own.resize(n, 0.0);
        &mut own
    };
    for (k, &p) in perm.iter().enumerate() {
        y[k] = rhs[p as usize];
    }
    dense::solve(a, n, kind, y);
    for (k, &p) in perm.iter().enumerate() {
        rhs[p as usize] = y[k];
    }
    set_info(0);
}

/// MA27's checks of `N` and `NZ` shared by `ma27ad_` and `ma27bd_`: `INFO(1) = -1` for
/// `N < 1`, `-2` for `NZ < 0` (with the value in `INFO(2)`), else both as sizes.
fn order_and_entries(info: &mut [i32], n: i32, nz: i32) -> Option<(usize, usize)> {
    if n < 1 {
        info[0] = -1;
        info[1] = n;
        None
    } else if nz < 0 {
        info[0] = -2;
        info[1] = nz;
        None
    } else {
        Some((n as usize, nz as usize))
    }
}
