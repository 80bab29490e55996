//! The C callbacks Ipopt calls during [`crate::nlp::Solver::solve`], and the context they reach
//! through `user_data`.
//!
//! Ipopt allocates the gradient, constraint, Jacobian and Hessian buffers it passes here
//! uninitialised (`new Number[n]`, and later reuses them holding the previous evaluation), so
//! every output buffer is zeroed before safe code sees it as `&mut [f64]`: an implementation
//! may accumulate (`grad[i] += ...`), and [`all_finite`] checks only values the implementation
//! wrote or left at zero.

use std::cell::Cell;
use std::os::raw::{c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use crate::nlp::linear_solver::set_ldl_stop_hook;

use crate::nlp::options::StopPoll;
use crate::nlp::problem::NlpProblem;
use crate::nlp::solver::{IterationInfo, Observer, ObserverAction};
use crate::nlp::sys;

/// Everything the C callbacks reach through `user_data`.
pub(crate) struct Context<'a, 'o, P: ?Sized> {
    pub(crate) problem: &'a mut P,
    pub(crate) observer: Option<&'o mut dyn Observer>,
    pub(crate) jacobian_structure: Vec<(sys::Index, sys::Index)>,
    pub(crate) hessian_structure: Vec<(sys::Index, sys::Index)>,
    pub(crate) panic: Option<String>,
    pub(crate) iterations: usize,
    /// The barrier parameter of the last iteration.
    pub(crate) mu: f64,
    pub(crate) callback_time: Duration,
    /// Polled before every evaluation and at every iteration.
    pub(crate) stop: Option<StopPoll>,
    /// Set once `stop` asked to stop: every later callback fails at once.
    pub(crate) stopped: bool,
}

impl<P: ?Sized> Context<'_, '_, P> {
    /// Whether the solve is to stop (polling `stop` until it says so once).
    fn stop_requested(&mut self) -> bool {
        if !self.stopped && self.stop.as_ref().is_some_and(StopPoll::requested) {
            self.stopped = true;
        }
        self.stopped
    }
}

/// The stop poll handed to the LDLᵀ library for one solve, so that a stop also ends a
/// factorization (`ffi/ldl/src/stop.rs`): installed on the solving thread by [`Self::install`],
/// cleared when dropped.
pub(crate) struct FactorizationStop {
    /// Boxed: the library holds its address until the hook is cleared.
    hook: Box<HookData>,
}

struct HookData {
    poll: StopPoll,
    /// Set once the poll asked to stop from inside a factorization.
    fired: Cell<bool>,
}

/// The hook the library calls: the poll, never unwinding into the library (a panicking poll
/// stops).
unsafe extern "C" fn poll_from_factorization(data: *mut c_void) -> c_int {
    // SAFETY: `data` is the `HookData` of a live `FactorizationStop` (the hook is cleared
    // before it is dropped), used on its own thread only.
    let hook = unsafe { &*(data as *const HookData) };
    let stop = catch_unwind(AssertUnwindSafe(|| hook.poll.requested())).unwrap_or(true);
    if stop {
        hook.fired.set(true);
    }
    c_int::from(stop)
}

impl FactorizationStop {
    /// Installs `poll` as the LDLᵀ library's stop hook for this thread; `None` when there is
    /// no poll or the library is not loaded (MUMPS cannot be interrupted).
    pub(crate) fn install(poll: Option<&StopPoll>) -> Option<Self> {
        let hook = Box::new(HookData {
            poll: poll?.clone(),
            fired: Cell::new(false),
        });
        let data = &*hook as *const HookData as *mut c_void;
        // SAFETY: the hook does not unwind and its data lives in the box until `drop` clears
        // the hook on this thread (the struct is neither Send nor Sync: `Cell`).
        let set = unsafe { set_ldl_stop_hook(Some(poll_from_factorization), data) };
        set.then_some(Self { hook })
    }

    /// Whether a factorization was stopped by the poll.
    pub(crate) fn fired(&self) -> bool {
        self.hook.fired.get()
    }
}

impl Drop for FactorizationStop {
    fn drop(&mut self) {
        // SAFETY: clearing the hook set in `install`, on the same thread.
        unsafe { set_ldl_stop_hook(None, std::ptr::null_mut()) };
    }
}

const TRUE: sys::Bool = 1;
const FALSE: sys::Bool = 0;

/// Runs one callback body with panic capture, timing and the "already panicked" short cut;
/// with `poll`, the stop request is polled first and a stop fails the callback at once.
///
/// # Safety
/// `user_data` must be the pointer to a live `Context<P>` passed to `IpoptSolve`.
unsafe fn with_context<P: NlpProblem + ?Sized>(
    user_data: sys::UserDataPtr,
    poll: bool,
    body: impl FnOnce(&mut Context<'_, '_, P>) -> bool,
) -> sys::Bool {
    // SAFETY: guaranteed by the caller; Ipopt calls back on the solving thread only, so this is
    // the only live reference to the context.
    let ctx = unsafe { &mut *(user_data as *mut Context<'_, '_, P>) };
    if ctx.panic.is_some() || (poll && ctx.stop_requested()) {
        return FALSE;
    }
    let started = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| body(&mut *ctx)));
    ctx.callback_time += started.elapsed();
    match outcome {
        Ok(true) => TRUE,
        Ok(false) => FALSE,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "panic with a non-string payload".to_owned());
            ctx.panic = Some(message);
            FALSE
        }
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Zeroes `len` elements at `ptr` and returns them as a slice.
///
/// # Safety
/// `ptr` must be valid for writes of `len` elements (initialised or not), properly aligned,
/// not aliased for the returned lifetime, and non-null when `len > 0`.
unsafe fn zeroed_mut<'b, T: Copy>(ptr: *mut T, len: usize) -> &'b mut [T] {
    if len == 0 {
        return &mut [];
    }
    // SAFETY: guaranteed by the caller. All-zero bytes are a valid `f64` (0.0) and a valid
    // `c_int` (0); after `write_bytes` every element is initialised, so the slice never shows
    // safe code memory Ipopt left uninitialised.
    unsafe {
        std::ptr::write_bytes(ptr, 0, len);
        std::slice::from_raw_parts_mut(ptr, len)
    }
}

/// `x` (length `n`) as a slice.
///
/// # Safety
/// `x` must point to `n` initialised values (Ipopt's current iterate) when `n > 0`.
unsafe fn point<'b>(x: *const sys::Number, n: sys::Index) -> &'b [f64] {
    if n <= 0 || x.is_null() {
        return &[];
    }
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts(x, n as usize) }
}

/// Fills Ipopt's structure arrays from `structure` (both zeroed first).
///
/// # Safety
/// `i_row` and `j_col` must be valid for writes of `len` indices each.
unsafe fn write_structure(
    structure: &[(sys::Index, sys::Index)],
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    len: usize,
) {
    // SAFETY: guaranteed by the caller.
    let (rows, cols) = unsafe { (zeroed_mut(i_row, len), zeroed_mut(j_col, len)) };
    for ((r, c), &(sr, sc)) in rows.iter_mut().zip(cols.iter_mut()).zip(structure) {
        *r = sr;
        *c = sc;
    }
}

/// # Safety
/// Called by Ipopt only, with `x` of length `n` and `user_data` from `IpoptSolve`.
pub(crate) unsafe extern "C" fn eval_f<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_value: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes the iterate of length n and a valid output pointer, written only
    // through the raw pointer.
    unsafe {
        let x = point(x, n);
        with_context::<P>(user_data, true, |ctx| match ctx.problem.objective(x) {
            Ok(f) if f.is_finite() => {
                *obj_value = f;
                true
            }
            _ => false,
        })
    }
}

/// # Safety
/// Called by Ipopt only, with arrays of length `n` and `user_data` from `IpoptSolve`.
pub(crate) unsafe extern "C" fn eval_grad_f<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    grad_f: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes the iterate and a distinct output buffer of length n; the output
    // is zeroed before it is seen as a slice.
    unsafe {
        let x = point(x, n);
        let grad = zeroed_mut(grad_f, n.max(0) as usize);
        with_context::<P>(user_data, true, |ctx| {
            ctx.problem.gradient(x, grad).is_ok() && all_finite(grad)
        })
    }
}

/// # Safety
/// Called by Ipopt only, with `x` of length `n`, `g` of length `m`.
pub(crate) unsafe extern "C" fn eval_g<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    m: sys::Index,
    g: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    if m <= 0 {
        return TRUE;
    }
    // SAFETY: Ipopt passes the iterate and a distinct output buffer of length m; the output is
    // zeroed before it is seen as a slice.
    unsafe {
        let x = point(x, n);
        let g = zeroed_mut(g, m as usize);
        with_context::<P>(user_data, true, |ctx| {
            ctx.problem.constraints(x, g).is_ok() && all_finite(g)
        })
    }
}

/// # Safety
/// Called by Ipopt only: with `values` null it asks for the structure (`i_row`, `j_col` of
/// length `nele_jac`), else for the values at `x`.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe extern "C" fn eval_jac_g<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    _m: sys::Index,
    nele_jac: sys::Index,
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    values: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    if nele_jac <= 0 {
        return TRUE;
    }
    let len = nele_jac as usize;
    // SAFETY: Ipopt passes arrays of the declared sizes (`nele_jac` is the structure's length,
    // declared in `CreateIpoptProblem`); `x` may be null in the structure call and is not read
    // then. Every output is zeroed before it is seen as a slice.
    unsafe {
        if values.is_null() {
            with_context::<P>(user_data, false, |ctx| {
                write_structure(&ctx.jacobian_structure, i_row, j_col, len);
                true
            })
        } else {
            let x = point(x, n);
            let vals = zeroed_mut(values, len);
            with_context::<P>(user_data, true, |ctx| {
                ctx.problem.jacobian_values(x, vals).is_ok() && all_finite(vals)
            })
        }
    }
}

/// # Safety
/// Called by Ipopt only (never under `limited-memory`): with `values` null it asks for the
/// structure, else for the values at `x`, `lambda` (length `m`).
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe extern "C" fn eval_h<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_factor: sys::Number,
    m: sys::Index,
    lambda: *mut sys::Number,
    _new_lambda: sys::Bool,
    nele_hess: sys::Index,
    i_row: *mut sys::Index,
    j_col: *mut sys::Index,
    values: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    if nele_hess <= 0 {
        // No Hessian was declared: Ipopt 3.11 requires the callback even under limited-memory,
        // which never calls it with a non-empty structure.
        return TRUE;
    }
    let len = nele_hess as usize;
    // SAFETY: as in `eval_jac_g`; `lambda` holds m initialised multipliers.
    unsafe {
        if values.is_null() {
            with_context::<P>(user_data, false, |ctx| {
                write_structure(&ctx.hessian_structure, i_row, j_col, len);
                true
            })
        } else {
            let x = point(x, n);
            let lambda = point(lambda, m);
            let vals = zeroed_mut(values, len);
            with_context::<P>(user_data, true, |ctx| {
                ctx.problem
                    .hessian_values(x, obj_factor, lambda, vals)
                    .is_ok()
                    && all_finite(vals)
            })
        }
    }
}

/// # Safety
/// Called by Ipopt only, once per iteration, with `user_data` from `IpoptSolve`.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe extern "C" fn intermediate<P: NlpProblem + ?Sized>(
    alg_mod: sys::Index,
    iter_count: sys::Index,
    obj_value: sys::Number,
    inf_pr: sys::Number,
    inf_du: sys::Number,
    mu: sys::Number,
    d_norm: sys::Number,
    _regularization_size: sys::Number,
    alpha_du: sys::Number,
    alpha_pr: sys::Number,
    ls_trials: sys::Index,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    let info = IterationInfo {
        iteration: iter_count.max(0) as usize,
        objective: obj_value,
        inf_pr,
        inf_du,
        mu,
        d_norm,
        alpha_pr,
        alpha_du,
        ls_trials: ls_trials.max(0) as usize,
        restoration: alg_mod == 1,
    };
    // SAFETY: forwarded from Ipopt, see above. A recorded panic makes this return FALSE, which
    // stops the solve.
    unsafe {
        with_context::<P>(user_data, true, |ctx| {
            ctx.iterations = info.iteration;
            ctx.mu = info.mu;
            match ctx.observer.as_mut() {
                Some(obs) => obs.on_iteration(&info) == ObserverAction::Continue,
                None => true,
            }
        })
    }
}
