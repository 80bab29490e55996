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
//! [`crate::nlp::EvalFailure`]. The buffers Ipopt hands to a callback are zeroed before the
//! problem sees them (see `callbacks`), and a solve started from inside a callback on the same
//! thread is refused with [`SolverError::NestedSolve`] (the lock is this thread's). A
//! [`SolverOptions::stop_when`] poll is checked before every evaluation and at every
//! iteration: once it fires, every later callback fails at once and the solve ends with
//! [`IpoptStatus::UserRequestedStop`]. With the LDLᵀ library loaded, the poll is also its stop
//! hook for the length of the solve (`ffi/ldl/src/stop.rs`): a stop abandons a factorization
//! within one pivot step, Ipopt takes that as a fatal error of the linear solver and returns,
//! and the solve ends the same way. A MUMPS factorization is not interrupted.
//!
//! # Checks and output
//! The problem's definition is checked before Ipopt sees it ([`ProblemError`]). Nothing Ipopt
//! prints reaches stdout: a rejected option's text goes into [`SolverError::InvalidOption`],
//! and at a `print_level` above 0 the solve's output goes to a [`LogSink`].

use std::cell::Cell;
use std::ffi::CString;
use std::os::raw::c_void;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::nlp::callbacks::{
    eval_f, eval_g, eval_grad_f, eval_h, eval_jac_g, intermediate, Context, FactorizationStop,
};
use crate::nlp::capture::{global_log_sink, LogSink, SolveCapture, StdoutCapture};
use crate::nlp::definition::Definition;
pub use crate::nlp::error::{BoundKind, ProblemError, SolverError};
use crate::nlp::linear_solver::{self, LinearSolver};
use crate::nlp::options::{read_option_file, OptionValue, SolverOptions};
use crate::nlp::problem::NlpProblem;
use crate::nlp::status::{IpoptStatus, Status};
use crate::nlp::sys;

/// Held for the whole of every solve (see the module docs).
static SOLVE_LOCK: Mutex<()> = Mutex::new(());

thread_local! {
    /// True while this thread runs a solve: a solve started from one of its callbacks would
    /// wait for ever on [`SOLVE_LOCK`], which this thread holds.
    static IN_SOLVE: Cell<bool> = const { Cell::new(false) };
}

/// Marks this thread as inside a solve until dropped.
struct InSolve;

impl InSolve {
    fn enter() -> Result<Self, SolverError> {
        if IN_SOLVE.with(|f| f.replace(true)) {
            return Err(SolverError::NestedSolve);
        }
        Ok(Self)
    }
}

impl Drop for InSolve {
    fn drop(&mut self) {
        IN_SOLVE.with(|f| f.set(false));
    }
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
    /// The barrier parameter at the last iteration (NaN when none was reported): a warm
    /// start's `mu_init`.
    pub mu: f64,
    /// Wall time of the solve, seconds (the lock wait excluded).
    pub seconds: f64,
    /// Wall time spent inside the problem's callbacks, seconds.
    pub callback_seconds: f64,
    /// The linear solver Ipopt factorized the KKT systems with.
    pub linear_solver: LinearSolver,
}

/// Solves [`NlpProblem`]s with Ipopt. Cheap to create; holds options and an optional
/// [`LogSink`] for what Ipopt prints.
#[derive(Clone, Default)]
pub struct Solver {
    options: SolverOptions,
    log_sink: Option<LogSink>,
}

impl std::fmt::Debug for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solver")
            .field("options", &self.options)
            .field("log_sink", &self.log_sink.as_ref().map(|_| "LogSink"))
            .finish()
    }
}

impl Solver {
    /// A solver with these options.
    pub fn new(options: SolverOptions) -> Self {
        Self {
            options,
            log_sink: None,
        }
    }

    /// Sends what Ipopt prints during this solver's solves (at a `print_level` above 0, for
    /// example under [`SolverOptions::verbose`]) to `sink`, one line per call, instead of the
    /// process-wide sink of [`crate::nlp::set_log_sink`]. Nothing ever goes to stdout.
    pub fn with_log_sink(mut self, sink: LogSink) -> Self {
        self.log_sink = Some(sink);
        self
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
        // A nested solve is refused before anything else: the lock below is this thread's.
        let _in_solve = InSolve::enter()?;
        let definition = Definition::read(&*problem)?;
        let nele_jac = definition.nele_jac();
        let nele_hess = definition.nele_hess();
        let Definition {
            n: n_c,
            m: m_c,
            mut x_l,
            mut x_u,
            mut g_l,
            mut g_u,
            mut x,
            jacobian_structure,
            hessian_structure,
        } = definition;
        let (n, m) = (n_c as usize, m_c as usize);
        let has_hessian = hessian_structure.is_some();
        let hessian_structure = hessian_structure.unwrap_or_default();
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
        let mut lambda = vec![0.0; m];
        let mut z_lower = vec![0.0; n];
        let mut z_upper = vec![0.0; n];
        // Ipopt reads a warm start's multipliers from the arrays it writes its own into.
        if problem.initial_multipliers(&mut lambda, &mut z_lower, &mut z_upper) {
            options.push((
                "warm_start_init_point".into(),
                OptionValue::Str("yes".into()),
            ));
        }
        let kkt_rows = linear_solver::kkt_rows(n, m);
        let selection = linear_solver::resolve(&self.options, kkt_rows);
        options.extend(linear_solver::ipopt_options(selection.solver));
        options.extend(crate::nlp::options::size_defaults(kkt_rows));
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
            mu: f64::NAN,
            callback_time: Duration::ZERO,
            stop: self.options.stop_poll().cloned(),
            stopped: false,
        };
        let mut g = vec![0.0; m];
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
            // Every condition under which Ipopt 3.11 returns NULL was checked in
            // `Definition::read`; this is what remains.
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
        // Ipopt prints during the solve only above print_level 0 (the last setting wins); its
        // text then goes to the log sink, never to stdout (see `capture`).
        let prints = options
            .iter()
            .rev()
            .find(|(name, ..)| name == "print_level")
            .is_some_and(|(_, _, candidates, _)| candidates.first() != Some(&OptionValue::Int(0)));
        let capture =
            prints.then(|| SolveCapture::start(self.log_sink.clone().or_else(global_log_sink)));
        // A stop also ends a factorization of the LDL^T library (MUMPS's cannot be interrupted).
        let factorization_stop = FactorizationStop::install(ctx.stop.as_ref());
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
        if factorization_stop.is_some_and(|f| f.fired()) {
            // Ipopt took the abandoned factorization as a fatal error of the linear solver.
            ctx.stopped = true;
        }
        if let Some(capture) = capture {
            capture.finish();
        }
        let seconds = started.elapsed().as_secs_f64();
        if let Some(message) = ctx.panic.take() {
            return Err(SolverError::CallbackPanicked(message));
        }
        // A requested stop failed every later callback: whatever Ipopt made of that (a failed
        // evaluation of the starting point, a line search cut short), the user stopped it.
        let ipopt_status = if ctx.stopped {
            IpoptStatus::UserRequestedStop
        } else {
            IpoptStatus::from_code(code.0)
        };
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
            mu: ctx.mu,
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

#[cfg(test)]
mod tests;
