//! A stop hook polled inside a factorization, so that a solve can be interrupted (Ctrl-C, a
//! time limit) within one pivot step rather than after a whole factorization.
//!
//! The caller (effopt, which loads this library with `dlopen`) sets the hook with
//! [`effopt_ldl_set_stop`] before Ipopt's solve and clears it afterwards, on the thread that
//! runs the solve: the hook is kept per thread, and Ipopt calls `ma27bd_` on the thread that
//! called `IpoptSolve`. The sparse path polls [`requested`] before each pivot step of each
//! front; once the hook says stop, `ma27bd_` returns `INFO(1) =` [`STOPPED`], a code that
//! Ipopt 3.11's `Ma27TSolverInterface::Factorization` neither retries with larger arrays (`-3`,
//! `-4`) nor takes as a singular matrix (`-5`, `3`): any other nonzero `IFLAG` is its
//! `SYMSOLVER_FATAL_ERROR`, which ends the search-direction computation. The dense path (at
//! most [`crate::ma27::DENSE_MAX_ROWS`] rows) takes milliseconds and is not polled.

use std::cell::Cell;
use std::os::raw::{c_int, c_void};

use crate::ma27::Int;

/// `INFO(1)` of a factorization abandoned because the stop hook asked (not an MA27 code).
pub const STOPPED: Int = -9;

/// The hook: called with the caller's `data`, nonzero to stop.
pub type StopHook = unsafe extern "C" fn(data: *mut c_void) -> c_int;

thread_local! {
    static HOOK: Cell<Option<(StopHook, *mut c_void)>> = const { Cell::new(None) };
}

/// Sets this thread's stop hook (`hook` called with `data`), or clears it when `hook` is null.
/// Not an HSL routine.
///
/// # Safety
/// Until it is cleared (or replaced), `hook` must be safe to call with `data` on this thread
/// at any time during a factorization, and must not unwind.
#[no_mangle]
pub unsafe extern "C" fn effopt_ldl_set_stop(hook: Option<StopHook>, data: *mut c_void) {
    HOOK.with(|h| h.set(hook.map(|f| (f, data))));
}

/// Whether this thread's hook asks to stop (false when none is set).
pub fn requested() -> bool {
    match HOOK.with(Cell::get) {
        // SAFETY: the contract of `effopt_ldl_set_stop`: callable with its data until cleared.
        Some((f, data)) => unsafe { f(data) != 0 },
        None => false,
    }
}

/// Returned by a factorization the stop hook interrupted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Stopped;

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    unsafe extern "C" fn after_count(data: *mut c_void) -> c_int {
        // SAFETY: the tests pass a pointer to an AtomicUsize that outlives the hook.
        let left = unsafe { &*(data as *const AtomicUsize) };
        c_int::from(left.fetch_sub(1, Ordering::SeqCst) <= 1)
    }

    #[test]
    fn the_hook_is_polled_only_while_set_and_only_on_its_thread() {
        assert!(!requested());
        let left = AtomicUsize::new(2);
        // SAFETY: `left` outlives the hook, which is cleared below.
        unsafe { effopt_ldl_set_stop(Some(after_count), &left as *const _ as *mut c_void) };
        assert!(!requested());
        assert!(std::thread::spawn(|| !requested()).join().unwrap());
        assert!(requested());
        // SAFETY: clearing.
        unsafe { effopt_ldl_set_stop(None, std::ptr::null_mut()) };
        assert!(!requested());
    }

    /// Analyses and factorizes the tridiagonal matrix with diagonal `(-1)^i (2 + i/n)` and
    /// off-diagonal 1 (indefinite, on the sparse path), solves `M x = M 1` when it factorized,
    /// and returns `INFO(1)` and the largest error of `x` against 1.
    fn factorize_tridiagonal(n: usize) -> (Int, f64) {
        use crate::ma27::{ma27ad_, ma27bd_, ma27cd_, ma27id_};
        let (mut irn, mut icn, mut a) = (Vec::new(), Vec::new(), Vec::new());
        for i in 0..n {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            irn.push(i as Int + 1);
            icn.push(i as Int + 1);
            a.push(sign * (2.0 + i as f64 / n as f64));
            if i + 1 < n {
                irn.push(i as Int + 2);
                icn.push(i as Int + 1);
                a.push(1.0);
            }
        }
        let (n_i, nz) = (n as Int, a.len() as Int);
        let (mut icntl, mut cntl, mut info) = ([0 as Int; 30], [0.0; 5], [0 as Int; 20]);
        let (mut ikeep, mut iw1, mut nsteps, mut ops) = (vec![0; 3 * n], vec![0; 2 * n], 0, 0.0);
        // SAFETY: arrays of the sizes MA27 specifies, alive for the calls.
        unsafe {
            ma27id_(icntl.as_mut_ptr(), cntl.as_mut_ptr());
            ma27ad_(
                &n_i,
                &nz,
                irn.as_ptr(),
                icn.as_ptr(),
                std::ptr::null_mut(),
                &0,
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
        assert_eq!(info[0], 0);
        let (la, liw) = (2 * info[4], 2 * info[5]);
        let mut values = a.clone();
        values.resize(la as usize, 0.0);
        let (mut iw, mut maxfrt) = (vec![0 as Int; liw as usize], 0);
        // SAFETY: as above; A of LA, IW of LIW.
        unsafe {
            ma27bd_(
                &n_i,
                &nz,
                irn.as_ptr(),
                icn.as_ptr(),
                values.as_mut_ptr(),
                &la,
                iw.as_mut_ptr(),
                &liw,
                ikeep.as_mut_ptr(),
                &nsteps,
                &mut maxfrt,
                iw1.as_mut_ptr(),
                icntl.as_ptr(),
                cntl.as_ptr(),
                info.as_mut_ptr(),
            );
        }
        if info[0] != 0 {
            return (info[0], f64::NAN);
        }
        // b = M 1: row sums.
        let mut rhs = vec![0.0; n];
        for ((&r, &c), &v) in irn.iter().zip(&icn).zip(&a) {
            rhs[r as usize - 1] += v;
            if r != c {
                rhs[c as usize - 1] += v;
            }
        }
        let mut w = vec![0.0; maxfrt.max(1) as usize];
        let mut solve_info = [0 as Int; 20];
        // SAFETY: as above; W of MAXFRT, RHS of N.
        unsafe {
            ma27cd_(
                &n_i,
                values.as_ptr(),
                &la,
                iw.as_ptr(),
                &liw,
                w.as_mut_ptr(),
                &maxfrt,
                rhs.as_mut_ptr(),
                iw1.as_mut_ptr(),
                &nsteps,
                icntl.as_ptr(),
                solve_info.as_mut_ptr(),
            );
        }
        assert_eq!(solve_info[0], 0);
        (0, rhs.iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max))
    }

    #[test]
    fn a_stop_abandons_the_sparse_factorization_with_a_code_ipopt_takes_as_fatal() {
        let n = crate::ma27::DENSE_MAX_ROWS + 100;
        let polls = AtomicUsize::new(usize::MAX);
        // SAFETY: `polls` outlives the hook, which is cleared below.
        unsafe { effopt_ldl_set_stop(Some(after_count), &polls as *const _ as *mut c_void) };
        let (code, error) = factorize_tridiagonal(n);
        assert_eq!(code, 0);
        assert!(error < 1e-10, "{error}");
        // Polled before each pivot: far more than 10 times for n pivots.
        let made = usize::MAX - polls.load(Ordering::SeqCst);
        assert!(made >= n / 2, "{made} polls");
        polls.store(10, Ordering::SeqCst);
        assert_eq!(factorize_tridiagonal(n).0, STOPPED);
        // Not an MA27 code Ipopt retries (-3, -4) or takes as singular (-5, 3).
        assert!(![0, -3, -4, -5, 3].contains(&STOPPED));
        // SAFETY: clearing.
        unsafe { effopt_ldl_set_stop(None, std::ptr::null_mut()) };
        let (code, error) = factorize_tridiagonal(n);
        assert_eq!(code, 0);
        assert!(error < 1e-10, "{error}");
    }
}
