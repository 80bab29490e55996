//! The errors of [`crate::nlp::Solver::solve`]: a rejected option, an inconsistent problem
//! definition (each kind its own variant of [`ProblemError`], found before Ipopt sees the
//! problem), a solve started inside a callback, a panicking callback.

use thiserror::Error;

/// What went wrong before or around a solve (a solve that merely fails to converge is not an
/// error: it is a [`crate::nlp::SolveResult`] with its status).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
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
    /// The option file named by [`crate::nlp::SolverOptions::option_file`] cannot be read or
    /// has a line that is not `name value`.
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
    /// The problem's sizes, bounds, starting point or structures are inconsistent.
    #[error("invalid problem definition: {0}")]
    InvalidProblem(#[from] ProblemError),
    /// Ipopt could not create a problem that passed every check of [`ProblemError`].
    #[error("Ipopt could not create the problem")]
    CreateFailed,
    /// [`crate::nlp::Solver::solve`] was called from inside a callback of a solve running on
    /// the same thread. Ipopt 3.11 is not re-entrant and the process-wide solve lock is held,
    /// so the inner solve is refused instead of deadlocking.
    #[error("a solve was started inside a callback of another solve on the same thread")]
    NestedSolve,
    /// A callback panicked; the solve was stopped.
    #[error("a problem callback panicked: {0}")]
    CallbackPanicked(String),
}

/// Which bounds a [`ProblemError`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum BoundKind {
    /// `x_L <= x <= x_U`.
    Variable,
    /// `g_L <= g(x) <= g_U`.
    Constraint,
}

impl std::fmt::Display for BoundKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            BoundKind::Variable => "variable",
            BoundKind::Constraint => "constraint",
        })
    }
}

/// An inconsistency in an [`crate::nlp::NlpProblem`]'s definition, found before Ipopt is
/// called (Ipopt itself would answer most of them with a bare NULL).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ProblemError {
    /// `n = 0`: Ipopt needs at least one variable.
    #[error("the problem has no variables")]
    NoVariables,
    /// A count does not fit Ipopt's 32-bit index.
    #[error("the {what} ({count}) exceeds Ipopt's index range")]
    TooLarge {
        /// What was counted.
        what: &'static str,
        /// The count.
        count: usize,
    },
    /// `m > 0` constraints with no Jacobian entry: every constraint would be constant.
    #[error("{constraints} constraints but an empty Jacobian structure")]
    EmptyJacobian {
        /// The number of constraints.
        constraints: usize,
    },
    /// A Jacobian structure entry outside the `m x n` matrix.
    #[error("Jacobian entry {entry} at ({row}, {col}) is outside {rows} x {cols}")]
    JacobianEntryOutOfRange {
        /// Its position in the structure.
        entry: usize,
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
        /// `m`.
        rows: usize,
        /// `n`.
        cols: usize,
    },
    /// A Hessian structure entry outside the lower triangle of the `n x n` matrix.
    #[error("Hessian entry {entry} at ({row}, {col}) is not in the lower triangle of {n} x {n}")]
    HessianEntryOutOfRange {
        /// Its position in the structure.
        entry: usize,
        /// Its row.
        row: usize,
        /// Its column.
        col: usize,
        /// `n`.
        n: usize,
    },
    /// A bound that is NaN, a lower bound of `+inf` or an upper bound of `-inf`.
    #[error("{kind} {index} has the {} bound {value}", if *lower { "lower" } else { "upper" })]
    NonFiniteBound {
        /// Variable or constraint bounds.
        kind: BoundKind,
        /// The variable's or constraint's index.
        index: usize,
        /// True for the lower bound.
        lower: bool,
        /// The bound.
        value: f64,
    },
    /// A lower bound above its upper bound.
    #[error("{kind} {index} has its lower bound {lower} above its upper bound {upper}")]
    CrossedBounds {
        /// Variable or constraint bounds.
        kind: BoundKind,
        /// The variable's or constraint's index.
        index: usize,
        /// The lower bound.
        lower: f64,
        /// The upper bound.
        upper: f64,
    },
    /// A starting point coordinate that is NaN or infinite.
    #[error("the starting point's coordinate {index} is {value}")]
    NonFiniteStart {
        /// The coordinate.
        index: usize,
        /// Its value.
        value: f64,
    },
}
