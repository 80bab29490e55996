//! Process-wide counts of the factorizations, for measurements: how many `ma27bd_` calls took
//! each path, the time they took, and the delayed pivots and largest front of the sparse path.
//! Relaxed atomics: the counts are thread-safe and never change what a routine computes.
//! [`effopt_ldl_counters`] reads them (a C symbol, for a process that loaded the library by
//! `dlopen`).

use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// `ma27bd_` calls that factorized on the dense path.
static DENSE: AtomicU64 = AtomicU64::new(0);
/// `ma27bd_` calls that factorized on the sparse path (including those that then reported
/// `-3` / `-4`).
static SPARSE: AtomicU64 = AtomicU64::new(0);
/// Nanoseconds spent in `ma27bd_`, both paths.
static NANOS: AtomicU64 = AtomicU64::new(0);
/// Pivots delayed on the sparse path, summed over its factorizations.
static DELAYED: AtomicU64 = AtomicU64::new(0);
/// Largest front of any sparse factorization, rows.
static MAX_FRONT: AtomicU64 = AtomicU64::new(0);
/// Orders computed from the values ([`crate::sparse::ordering`]).
static ORDERS: AtomicU64 = AtomicU64::new(0);
/// Largest order `N` factorized.
static MAX_ORDER: AtomicU64 = AtomicU64::new(0);

/// Number of counts [`effopt_ldl_counters`] writes.
pub const COUNT: usize = 7;

/// Adds a dense factorization of order `n` that took `nanos` nanoseconds.
pub fn dense(n: usize, nanos: u64) {
    DENSE.fetch_add(1, Relaxed);
    MAX_ORDER.fetch_max(n as u64, Relaxed);
    NANOS.fetch_add(nanos, Relaxed);
}

/// Adds a sparse factorization of order `n` that took `nanos` nanoseconds, with `delayed`
/// delays and a largest front of `front` rows.
pub fn sparse(n: usize, nanos: u64, delayed: usize, front: usize) {
    SPARSE.fetch_add(1, Relaxed);
    MAX_ORDER.fetch_max(n as u64, Relaxed);
    NANOS.fetch_add(nanos, Relaxed);
    DELAYED.fetch_add(delayed as u64, Relaxed);
    MAX_FRONT.fetch_max(front as u64, Relaxed);
}

/// Adds an order computed from the values.
pub fn order() {
    ORDERS.fetch_add(1, Relaxed);
}

/// The counts: dense factorizations, sparse factorizations, nanoseconds in `ma27bd_`, delayed
/// pivots, largest front, orders from the values, largest order.
pub fn read() -> [u64; COUNT] {
    [
        &DENSE, &SPARSE, &NANOS, &DELAYED, &MAX_FRONT, &ORDERS, &MAX_ORDER,
    ]
    .map(|c| c.load(Relaxed))
}

/// Writes up to `len` of the counts of [`read`] to `out` and returns how many there are
/// ([`COUNT`]). Not an HSL routine.
///
/// # Safety
/// `out` must point to `len` writable `u64` (or be null with `len = 0`).
#[no_mangle]
pub unsafe extern "C" fn effopt_ldl_counters(out: *mut u64, len: usize) -> usize {
    let counts = read();
    for (k, &c) in counts.iter().enumerate().take(len) {
        // SAFETY: k < len, the caller's contract.
        unsafe { *out.add(k) = c };
    }
    COUNT
}
