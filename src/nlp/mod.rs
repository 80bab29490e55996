//! The safe Ipopt layer: the only code that touches the generated bindings.
//!
//! - [`problem`]: the [`NlpProblem`] trait a nonlinear program implements;
//! - [`check`]: the finite-difference derivative checker every constraint and cost is tested with.

pub mod check;
pub mod problem;

pub use problem::{EvalFailure, EvalResult, NlpProblem};
