//! The safe Ipopt layer: the only code that touches the generated bindings.
//!
//! - [`problem`]: the [`NlpProblem`] trait a nonlinear program implements;
//! - [`solver`]: [`Solver`], which runs Ipopt on it (one solve at a time per process: Ipopt 3.11
//!   with MUMPS is not thread-safe, so a process-wide lock is held during each solve);
//! - [`options`], [`status`]: typed options, statuses and the termination model;
//! - [`residuals`]: the KKT residuals at a reported point;
//! - [`linear_solver`]: MUMPS or effopt's LDLᵀ (`ffi/ldl/`, loaded as Ipopt's `libhsl.so`);
//! - [`stall`]: an observer that ends solves whose line search no longer moves the iterate;
//! - [`check`]: the finite-difference derivative checker every constraint and cost is tested with.
//!
//! ```
//! use effopt::nlp::{EvalResult, NlpProblem, Solver, SolverOptions, Status};
//! /// min (x - 3)^2 s.t. x >= 0
//! struct Parabola;
//! impl NlpProblem for Parabola {
//!     fn num_variables(&self) -> usize { 1 }
//!     fn num_constraints(&self) -> usize { 0 }
//!     fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) { l[0] = 0.0; u[0] = f64::INFINITY; }
//!     fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
//!     fn initial_point(&self, x: &mut [f64]) { x[0] = 1.0; }
//!     fn objective(&mut self, x: &[f64]) -> EvalResult<f64> { Ok((x[0] - 3.0).powi(2)) }
//!     fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> { g[0] = 2.0 * (x[0] - 3.0); Ok(()) }
//!     fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> { Ok(()) }
//!     fn jacobian_structure(&self) -> Vec<(usize, usize)> { vec![] }
//!     fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> { Ok(()) }
//! }
//! let result = Solver::new(SolverOptions::default()).solve(&mut Parabola, None).unwrap();
//! assert_eq!(result.status, Status::Solved);
//! assert!((result.x[0] - 3.0).abs() < 1e-6);
//! ```

mod callbacks;
mod capture;
pub mod check;
mod definition;
mod error;
pub mod linear_solver;
pub mod options;
pub mod problem;
pub mod residuals;
pub mod solver;
pub mod stall;
pub mod status;
mod sys;

pub use capture::{set_log_sink, LogSink};
pub use error::{BoundKind, ProblemError, SolverError};
pub use options::{OptionValue, SolverOptions, StopPoll};
pub use problem::{EvalFailure, EvalResult, NlpProblem};
pub use residuals::Residuals;
pub use solver::{IterationInfo, Observer, ObserverAction, SolveResult, Solver};
pub use status::{classify, IpoptStatus, Status, StopRule, Termination};
