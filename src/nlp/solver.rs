//! The safe wrapper around Ipopt's C interface: one [`Solver::solve`] call per NLP.
//!
//! # Thread safety
//! Ipopt 3.11 with MUMPS is not thread-safe: two solves at once in one process crash inside
//! MUMPS (its maintainers: only from Ipopt 3.14 on is MUMPS kept from being called by parallel
//! threads). [`Solver::solve`] therefore holds a process-wide lock for the whole solve: solves
//! from several threads are correct but run one at a time. Parallel work goes across processes
//! (the grasp multi-start spawns workers).
//!
//! # Callbacks
//! Every callback runs inside `catch_unwind`: a panic in user code never unwinds into C. It is
//! recorded, every later callback fails at once, the intermediate callback stops the solve, and
//! [`Solver::solve`] returns [`SolverError::CallbackPanicked`]. A NaN or an infinity in any
//! evaluation is reported to Ipopt as a failed evaluation, so that Ipopt backtracks; so is an
//! [`crate::nlp::EvalFailure`].

use std::ffi::CString;
use std::os::raw::{c_int, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use thiserror::Error;

use crate::nlp::capture::StdoutCapture;
use crate::nlp::linear_solver::{self, LinearSolver};
use crate::nlp::options::{read_option_file, OptionValue, SolverOptions};
use crate::nlp::problem::NlpProblem;
use crate::nlp::status::{IpoptStatus, Status};
use crate::nlp::sys;

/// Held for the whole of every solve (see the module docs).
static SOLVE_LOCK: Mutex<()> = Mutex::new(());

/// What went wrong before or around a solve (a solve that merely fails to converge is not an
/// error: it is a [`SolveResult`] with its status).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SolverError {
    /// Ipopt rejected an option name or value.
    #[error("Ipopt rejected the option `{name}` = {value}{}: {message}", origin.as_deref().map(|o| format!(" ({o})")).unwrap_or_default())]
    InvalidOption {
        /// The option's name.
        name: String,
        /// Its value, as text.
        value: String,
        /// Where it was set: `FILE:LINE` of an option file, or `None` (set in code).
        origin: Option<String>,
        /// Ipopt's own words (its first line), or a summary when it said nothing.
        message: String,
    },
    /// The option file named by [`SolverOptions::option_file`] cannot be read or has a line
    /// that is not `name value`.
    #[error("{}: {reason}", path.display())]
    OptionFile {
        /// The file.
        path: std::path::PathBuf,
        /// Why (with the line number where it applies).
        reason: String,
    },
    /// An option name or value contains a NUL byte.
    #[error("the option `{0}` contains a NUL byte")]
    NulInOption(String),
    /// The problem's sizes or structure are inconsistent.
    #[error("invalid problem definition: {0}")]
    InvalidProblem(String),
    /// Ipopt could not create the problem.
    #[error("Ipopt could not create the problem")]
    CreateFailed,
    /// A callback panicked; the solve was stopped.
    #[error("a problem callback panicked: {0}")]
    CallbackPanicked(String),
}

/// The figures of one Ipopt iteration, as passed to its intermediate callback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationInfo {
    /// The iteration count.
    pub iteration: usize,
    /// The (unscaled) objective.
    pub objective: f64,
    /// Primal infeasibility.
    pub inf_pr: f64,
    /// Dual infeasibility.
    pub inf_du: f64,
    /// The barrier parameter.
    pub mu: f64,
    /// The norm of the primal step.
    pub d_norm: f64,
    /// The primal step size.
    pub alpha_pr: f64,
    /// The dual step size.
    pub alpha_du: f64,
    /// Line-search trials in this iteration.
    pub ls_trials: usize,
    /// True in the restoration phase.
    pub restoration: bool,
}

/// What an observer tells the solver after an iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObserverAction {
    /// Keep iterating.
    Continue,
    /// Stop: the solve ends with [`IpoptStatus::UserRequestedStop`].
    Stop,
}

/// Sees every iteration and can stop the solve (progress display, time limits, Ctrl-C).
pub trait Observer {
    /// Called after every iteration.
    fn on_iteration(&mut self, info: &IterationInfo) -> ObserverAction;
}

impl<F: FnMut(&IterationInfo) -> ObserverAction> Observer for F {
    fn on_iteration(&mut self, info: &IterationInfo) -> ObserverAction {
        self(info)
    }
}

/// The outcome of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveResult {
    /// Ipopt's own return code.
    pub ipopt_status: IpoptStatus,
    /// The file status it maps to (see [`Status`]'s `From<IpoptStatus>`).
    pub status: Status,
    /// The final iterate.
    pub x: Vec<f64>,
    /// The constraints at `x`.
    pub g: Vec<f64>,
    /// The constraint multipliers.
    pub lambda: Vec<f64>,
    /// The multipliers of the variables' lower bounds.
    pub z_lower: Vec<f64>,
    /// The multipliers of the variables' upper bounds.
    pub z_upper: Vec<f64>,
    /// The objective at `x`.
    pub objective: f64,
    /// Iterations taken.
    pub iterations: usize,
    /// Wall time of the solve, seconds (the lock wait excluded).
    pub seconds: f64,
    /// Wall time spent inside the problem's callbacks, seconds.
    pub callback_seconds: f64,
    /// The linear solver Ipopt factorized the KKT systems with.
    pub linear_solver: LinearSolver,
}

/// Solves [`NlpProblem`]s with Ipopt. Cheap to create; holds only options.
#[derive(Debug, Clone, Default)]
pub struct Solver {
    options: SolverOptions,
}

/// Everything the C callbacks reach through `user_data`.
struct Context<'a, 'o, P: ?Sized> {
    problem: &'a mut P,
    observer: Option<&'o mut dyn Observer>,
    jacobian_structure: Vec<(usize, usize)>,
    hessian_structure: Vec<(usize, usize)>,
    panic: Option<String>,
    iterations: usize,
    callback_time: Duration,
}

impl Solver {
    /// A solver with these options.
    pub fn new(options: SolverOptions) -> Self {
        Self { options }
    }

    /// The options.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// Solves `problem` from its initial point, reporting iterations to `observer`.
    ///
    /// Holds the process-wide solve lock (see the module docs).
    ///
    /// # Errors
    /// [`SolverError`] for a rejected option, an inconsistent problem, or a panicking callback.
    pub fn solve<P: NlpProblem + ?Sized>(
        &self,
        problem: &mut P,
        observer: Option<&mut dyn Observer>,
    ) -> Result<SolveResult, SolverError> {
        let n = problem.num_variables();
        let m = problem.num_constraints();
        let to_index = |v: usize, what: &str| {
            c_int::try_from(v).map_err(|_| SolverError::InvalidProblem(format!("{what} too large")))
        };
        let n_c = to_index(n, "variable count")?;
        let m_c = to_index(m, "constraint count")?;
        let mut x_l = vec![0.0; n];
        let mut x_u = vec![0.0; n];
        problem.variable_bounds(&mut x_l, &mut x_u);
        let mut g_l = vec![0.0; m];
        let mut g_u = vec![0.0; m];
        problem.constraint_bounds(&mut g_l, &mut g_u);
        let mut x = vec![0.0; n];
        problem.initial_point(&mut x);
        let jacobian_structure = problem.jacobian_structure();
        if let Some(&(r, c)) = jacobian_structure.iter().find(|&&(r, c)| r >= m || c >= n) {
            return Err(SolverError::InvalidProblem(format!(
                "Jacobian entry ({r}, {c}) outside {m} x {n}"
            )));
        }
        let hessian = problem.hessian_structure();
        if let Some(h) = &hessian {
            if let Some(&(r, c)) = h.iter().find(|&&(r, c)| r >= n || c > r) {
                return Err(SolverError::InvalidProblem(format!(
                    "Hessian entry ({r}, {c}) not in the lower triangle of {n} x {n}"
                )));
            }
        }
        let has_hessian = hessian.is_some();
        let hessian_structure = hessian.unwrap_or_default();
        let nele_jac = to_index(jacobian_structure.len(), "Jacobian size")?;
        let nele_hess = to_index(hessian_structure.len(), "Hessian size")?;

        let mut options: Vec<(String, OptionValue)> = vec![
            // Never read ./ipopt.opt implicitly (Ipopt 3.11: "Setting this option to an empty
            // string disables reading of an options file").
            ("option_file_name".into(), OptionValue::Str(String::new())),
            ("sb".into(), OptionValue::Str("yes".into())),
            (
                "print_level".into(),
                OptionValue::Int(if self.options.is_verbose() { 5 } else { 0 }),
            ),
        ];
        if !has_hessian {
            options.push((
                "hessian_approximation".into(),
                OptionValue::Str("limited-memory".into()),
            ));
        }
        let selection = linear_solver::resolve(&self.options, linear_solver::kkt_rows(n, m));
        options.extend(linear_solver::ipopt_options(selection.solver));
        options.extend(self.options.entries().iter().cloned());
        let file_entries = match self.options.option_file_path() {
            Some(path) => read_option_file(path)?,
            None => Vec::new(),
        };
        let options = options
            .into_iter()
            .map(|(k, v)| {
                let key =
                    CString::new(k.clone()).map_err(|_| SolverError::NulInOption(k.clone()))?;
                Ok((k, key, vec![v], None))
            })
            .chain(file_entries.into_iter().map(|e| {
                let key = CString::new(e.name.clone())
                    .map_err(|_| SolverError::NulInOption(e.name.clone()))?;
                Ok((e.name, key, e.candidates, Some(e.origin)))
            }))
            .collect::<Result<Vec<_>, SolverError>>()?;

        let mut ctx = Context {
            problem,
            observer,
            jacobian_structure,
            hessian_structure,
            panic: None,
            iterations: 0,
            callback_time: Duration::ZERO,
        };
        let mut g = vec![0.0; m];
        let mut lambda = vec![0.0; m];
        let mut z_lower = vec![0.0; n];
        let mut z_upper = vec![0.0; n];
        let mut objective = 0.0;

        let _guard = SOLVE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        let started = Instant::now();
        // SAFETY: the bound arrays have lengths n and m as declared; Ipopt copies them. The
        // callbacks are instantiated for this `P` and only ever receive the `user_data` pointer
        // below, which points to `ctx`, alive and exclusively borrowed until `FreeIpoptProblem`.
        let handle = unsafe {
            sys::CreateIpoptProblem(
                n_c,
                x_l.as_mut_ptr(),
                x_u.as_mut_ptr(),
                m_c,
                g_l.as_mut_ptr(),
                g_u.as_mut_ptr(),
                nele_jac,
                nele_hess,
                0,
                Some(eval_f::<P>),
                Some(eval_g::<P>),
                Some(eval_grad_f::<P>),
                Some(eval_jac_g::<P>),
                Some(eval_h::<P>),
            )
        };
        if handle.is_null() {
            return Err(SolverError::CreateFailed);
        }
        let problem_handle = ProblemHandle(handle);
        // What Ipopt prints about a rejected option goes into the error, not onto stdout
        // (each attempt is captured on its own: an option file's value is tried as an
        // integer, a number, then a string, and the last refusal is the one reported).
        let mut rejected = None;
        'options: for (name, key, candidates, origin) in &options {
            let mut said = String::new();
            for value in candidates {
                let capture = StdoutCapture::start();
                let ok = set_option(&problem_handle, name, key, value);
                said = capture.finish();
                if ok? {
                    continue 'options;
                }
            }
            rejected = Some((name, candidates.last(), origin, said));
            break;
        }
        if let Some((name, value, origin, said)) = rejected {
            let value = match value {
                Some(OptionValue::Str(s)) => format!("\"{s}\""),
                Some(OptionValue::Num(v)) => format!("{v}"),
                Some(OptionValue::Int(v)) => format!("{v}"),
                None => String::new(),
            };
            let message = said
                .lines()
                .map(str::trim)
                .find(|l| !l.is_empty())
                .unwrap_or("unknown option or value out of range")
                .to_owned();
            return Err(SolverError::InvalidOption {
                name: name.clone(),
                value,
                origin: origin.clone(),
                message,
            });
        }
        let user_data = &mut ctx as *mut Context<'_, '_, P> as *mut c_void;
        // SAFETY: the handle is live; `intermediate::<P>` only receives `user_data`, which
        // points to `ctx` (see above). The arrays have the lengths Ipopt expects (x, z: n;
        // g, lambda: m); a null pointer is never passed for a non-empty array.
        let code = unsafe {
            sys::SetIntermediateCallback(problem_handle.0, Some(intermediate::<P>));
            sys::IpoptSolve(
                problem_handle.0,
                x.as_mut_ptr(),
                g.as_mut_ptr(),
                &mut objective,
                lambda.as_mut_ptr(),
                z_lower.as_mut_ptr(),
                z_upper.as_mut_ptr(),
                user_data,
            )
        };
        drop(problem_handle);
        let seconds = started.elapsed().as_secs_f64();
        if let Some(message) = ctx.panic.take() {
            return Err(SolverError::CallbackPanicked(message));
        }
        let ipopt_status = IpoptStatus::from_code(code.0);
        Ok(SolveResult {
            ipopt_status,
            status: Status::from(ipopt_status),
            x,
            g,
            lambda,
            z_lower,
            z_upper,
            objective,
            iterations: ctx.iterations,
            seconds,
            callback_seconds: ctx.callback_time.as_secs_f64(),
            linear_solver: selection.solver,
        })
    }
}

/// Sets one option; `Ok(false)` when Ipopt rejects it.
fn set_option(
    handle: &ProblemHandle,
    name: &str,
    key: &CString,
    value: &OptionValue,
) -> Result<bool, SolverError> {
    // SAFETY: the handle is live; the strings are NUL-terminated and outlive the call (Ipopt
    // copies them). Ipopt does not write through the `char*` arguments.
    let ok = unsafe {
        match value {
            OptionValue::Str(s) => {
                let val = CString::new(s.as_str())
                    .map_err(|_| SolverError::NulInOption(name.to_owned()))?;
                sys::AddIpoptStrOption(handle.0, key.as_ptr() as *mut _, val.as_ptr() as *mut _)
            }
            OptionValue::Num(v) => sys::AddIpoptNumOption(handle.0, key.as_ptr() as *mut _, *v),
            OptionValue::Int(v) => sys::AddIpoptIntOption(handle.0, key.as_ptr() as *mut _, *v),
        }
    };
    Ok(ok != 0)
}

/// Frees the Ipopt problem on every path out of `solve`.
struct ProblemHandle(sys::IpoptProblem);

impl Drop for ProblemHandle {
    fn drop(&mut self) {
        // SAFETY: the handle came from `CreateIpoptProblem`, is non-null and freed only here.
        unsafe { sys::FreeIpoptProblem(self.0) }
    }
}

const TRUE: sys::Bool = 1;
const FALSE: sys::Bool = 0;

/// Runs one callback body with panic capture, timing and the "already panicked" short cut.
///
/// # Safety
/// `user_data` must be the pointer to a live `Context<P>` passed to `IpoptSolve`.
unsafe fn with_context<P: NlpProblem + ?Sized>(
    user_data: sys::UserDataPtr,
    body: impl FnOnce(&mut Context<'_, '_, P>) -> bool,
) -> sys::Bool {
    // SAFETY: guaranteed by the caller; Ipopt calls back on the solving thread only, so this is
    // the only live reference to the context.
    let ctx = unsafe { &mut *(user_data as *mut Context<'_, '_, P>) };
    if ctx.panic.is_some() {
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

/// # Safety
/// Called by Ipopt only, with `x` of length `n` and `user_data` from `IpoptSolve`.
unsafe extern "C" fn eval_f<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    obj_value: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes arrays of the declared sizes and a valid output pointer.
    unsafe {
        let x = std::slice::from_raw_parts(x, n as usize);
        with_context::<P>(user_data, |ctx| match ctx.problem.objective(x) {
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
unsafe extern "C" fn eval_grad_f<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    grad_f: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    // SAFETY: Ipopt passes arrays of the declared sizes.
    unsafe {
        let x = std::slice::from_raw_parts(x, n as usize);
        let grad = std::slice::from_raw_parts_mut(grad_f, n as usize);
        with_context::<P>(user_data, |ctx| {
            ctx.problem.gradient(x, grad).is_ok() && all_finite(grad)
        })
    }
}

/// # Safety
/// Called by Ipopt only, with `x` of length `n`, `g` of length `m`.
unsafe extern "C" fn eval_g<P: NlpProblem + ?Sized>(
    n: sys::Index,
    x: *mut sys::Number,
    _new_x: sys::Bool,
    m: sys::Index,
    g: *mut sys::Number,
    user_data: sys::UserDataPtr,
) -> sys::Bool {
    if m == 0 {
        return TRUE;
    }
    // SAFETY: Ipopt passes arrays of the declared sizes.
    unsafe {
        let x = std::slice::from_raw_parts(x, n as usize);
        let g = std::slice::from_raw_parts_mut(g, m as usize);
        with_context::<P>(user_data, |ctx| {
            ctx.problem.constraints(x, g).is_ok() && all_finite(g)
        })
    }
}

/// # Safety
/// Called by Ipopt only: with `values` null it asks for the structure (`i_row`, `j_col` of
/// length `nele_jac`), else for the values at `x`.
unsafe extern "C" fn eval_jac_g<P: NlpProblem + ?Sized>(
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
    if nele_jac == 0 {
        return TRUE;
    }
    let len = nele_jac as usize;
    // SAFETY: Ipopt passes arrays of the declared sizes; `x` may be null in the structure call.
    unsafe {
        if values.is_null() {
            let rows = std::slice::from_raw_parts_mut(i_row, len);
            let cols = std::slice::from_raw_parts_mut(j_col, len);
            with_context::<P>(user_data, |ctx| {
                for (k, &(r, c)) in ctx.jacobian_structure.iter().enumerate() {
                    rows[k] = r as sys::Index;
                    cols[k] = c as sys::Index;
                }
                true
            })
        } else {
            let x = std::slice::from_raw_parts(x, n as usize);
            let vals = std::slice::from_raw_parts_mut(values, len);
            with_context::<P>(user_data, |ctx| {
                ctx.problem.jacobian_values(x, vals).is_ok() && all_finite(vals)
            })
        }
    }
}

/// # Safety
/// Called by Ipopt only (never under `limited-memory`): with `values` null it asks for the
/// structure, else for the values at `x`, `lambda` (length `m`).
unsafe extern "C" fn eval_h<P: NlpProblem + ?Sized>(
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
    if nele_hess == 0 {
        // No Hessian was declared: Ipopt 3.11 requires the callback even under limited-memory,
        // which never calls it with a non-empty structure.
        return TRUE;
    }
    let len = nele_hess as usize;
    // SAFETY: Ipopt passes arrays of the declared sizes.
    unsafe {
        if values.is_null() {
            let rows = std::slice::from_raw_parts_mut(i_row, len);
            let cols = std::slice::from_raw_parts_mut(j_col, len);
            with_context::<P>(user_data, |ctx| {
                for (k, &(r, c)) in ctx.hessian_structure.iter().enumerate() {
                    rows[k] = r as sys::Index;
                    cols[k] = c as sys::Index;
                }
                true
            })
        } else {
            let x = std::slice::from_raw_parts(x, n as usize);
            let lambda: &[f64] = if m == 0 {
                &[]
            } else {
                std::slice::from_raw_parts(lambda, m as usize)
            };
            let vals = std::slice::from_raw_parts_mut(values, len);
            with_context::<P>(user_data, |ctx| {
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
unsafe extern "C" fn intermediate<P: NlpProblem + ?Sized>(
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
        with_context::<P>(user_data, |ctx| {
            ctx.iterations = info.iteration;
            match ctx.observer.as_mut() {
                Some(obs) => obs.on_iteration(&info) == ObserverAction::Continue,
                None => true,
            }
        })
    }
}
