//! Typed Ipopt options with effopt's defaults.

use crate::nlp::linear_solver::Choice;

/// One option value, passed to Ipopt's typed setter.
#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    /// A string option (`AddIpoptStrOption`).
    Str(String),
    /// A numeric option (`AddIpoptNumOption`).
    Num(f64),
    /// An integer option (`AddIpoptIntOption`).
    Int(i32),
}

/// Ipopt options, built fluently. Anything Ipopt 3.11 accepts can be set with
/// [`SolverOptions::string`], [`SolverOptions::number`] and [`SolverOptions::integer`]; an
/// unknown option or a bad value makes the solve fail with an error that names it.
///
/// Defaults (set before the user's options, so the user's win):
/// - `print_level = 0` and `sb = yes`: Ipopt prints nothing unless asked
///   ([`SolverOptions::verbose`]);
/// - `hessian_approximation = limited-memory` when the problem gives no Hessian.
///
/// ```
/// use effopt::nlp::SolverOptions;
/// let opts = SolverOptions::default().max_iterations(500).tolerance(1e-9);
/// assert_eq!(opts.entries().len(), 2);
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SolverOptions {
    entries: Vec<(String, OptionValue)>,
    verbose: bool,
    linear_solver: Option<Choice>,
}

impl SolverOptions {
    /// Sets a string option.
    pub fn string(mut self, name: &str, value: &str) -> Self {
        self.entries
            .push((name.to_owned(), OptionValue::Str(value.to_owned())));
        self
    }

    /// Sets a numeric option.
    pub fn number(mut self, name: &str, value: f64) -> Self {
        self.entries
            .push((name.to_owned(), OptionValue::Num(value)));
        self
    }

    /// Sets an integer option.
    pub fn integer(mut self, name: &str, value: i32) -> Self {
        self.entries
            .push((name.to_owned(), OptionValue::Int(value)));
        self
    }

    /// `max_iter`.
    pub fn max_iterations(self, n: usize) -> Self {
        self.integer("max_iter", i32::try_from(n).unwrap_or(i32::MAX))
    }

    /// `tol`, Ipopt's convergence tolerance.
    pub fn tolerance(self, tol: f64) -> Self {
        self.number("tol", tol)
    }

    /// Stops at a *stalled feasible point*: Ipopt's acceptable-point test set so that it ends
    /// (status `Solved_To_Acceptable_Level`) once, for `iterations` consecutive iterations, the
    /// constraint violation is within `constraint_tolerance`, complementarity within
    /// `complementarity` and the relative objective change below `objective_change`, whatever
    /// the dual infeasibility. For NLPs whose functions are not differentiable everywhere
    /// (signed distances on ridges, QP values at active-set changes), where the KKT conditions
    /// cannot be met tightly and the dual infeasibility stalls while the iterate stops moving.
    /// Callers still check their own constraint violation before calling a point solved.
    pub fn stall_acceptance(
        self,
        constraint_tolerance: f64,
        complementarity: f64,
        objective_change: f64,
        iterations: usize,
    ) -> Self {
        self.number("acceptable_tol", 1e20)
            .number("acceptable_dual_inf_tol", 1e20)
            .number("acceptable_constr_viol_tol", constraint_tolerance)
            .number("acceptable_compl_inf_tol", complementarity)
            .number("acceptable_obj_change_tol", objective_change)
            .integer(
                "acceptable_iter",
                i32::try_from(iterations).unwrap_or(i32::MAX),
            )
    }

    /// Lets Ipopt print its iteration table to stdout (`print_level = 5`).
    pub fn verbose(mut self, on: bool) -> Self {
        self.verbose = on;
        self
    }

    /// Whether Ipopt's console output is on.
    pub fn is_verbose(&self) -> bool {
        self.verbose
    }

    /// The linear solver (see [`crate::nlp::linear_solver`]); without it, the process-wide
    /// [`crate::nlp::linear_solver::default_choice`].
    pub fn linear_solver(mut self, choice: Choice) -> Self {
        self.linear_solver = Some(choice);
        self
    }

    /// The linear solver chosen with [`SolverOptions::linear_solver`], if any.
    pub fn linear_solver_choice(&self) -> Option<Choice> {
        self.linear_solver
    }

    /// The user's options in the order they were set.
    pub fn entries(&self) -> &[(String, OptionValue)] {
        &self.entries
    }
}
