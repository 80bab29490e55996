//! The trait a nonlinear program implements to be solved by [`crate::nlp::Solver`].
//!
//! The NLP is `min f(x)  s.t.  x_L <= x <= x_U,  g_L <= g(x) <= g_U`, with `n` variables and
//! `m` constraints. The Jacobian of `g` is sparse with a structure fixed for the whole solve.

use thiserror::Error;

/// An evaluation that could not be carried out at the given point (for example a grasp QP that
/// is infeasible there). Ipopt treats it as a failed evaluation and backtracks.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("evaluation failed: {reason}")]
pub struct EvalFailure {
    /// Why the evaluation failed.
    pub reason: String,
}

impl EvalFailure {
    /// A failure with a reason.
    pub fn new(reason: impl Into<String>) -> Self {
        Self {
            reason: reason.into(),
        }
    }
}

/// The result of one evaluation callback.
pub type EvalResult<T> = Result<T, EvalFailure>;

/// A nonlinear program with a sparse constraint Jacobian and an optional exact Hessian.
///
/// Evaluations take `&mut self` so that an implementation can cache work shared by several
/// callbacks at the same `x` (for example one signed-distance pass used by both `g` and its
/// Jacobian). Values that are NaN or infinite are reported to Ipopt as failed evaluations by
/// the solver, so implementations need not check for them.
pub trait NlpProblem {
    /// The number of variables `n`.
    fn num_variables(&self) -> usize;

    /// The number of constraints `m` (may be zero).
    fn num_constraints(&self) -> usize;

    /// Writes the variable bounds; use `f64::INFINITY` / `f64::NEG_INFINITY` for none.
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);

    /// Writes the constraint bounds; equal bounds make an equality constraint.
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]);

    /// Writes the starting point.
    fn initial_point(&self, x: &mut [f64]);

    /// The objective `f(x)`.
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64>;

    /// The gradient of the objective, dense, into `grad` (length `n`).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult<()>;

    /// The constraints `g(x)` into `g` (length `m`).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()>;

    /// The Jacobian's sparsity structure as `(row, col)` pairs; called once per solve. Every
    /// entry that can be non-zero anywhere must be listed (the derivative checker finds missing
    /// ones); duplicates are summed by Ipopt.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;

    /// The Jacobian's values, in the order of [`NlpProblem::jacobian_structure`].
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult<()>;

    /// The structure of the lower triangle of the Hessian of the Lagrangian, or `None` when the
    /// problem provides no Hessian (the solver then uses Ipopt's limited-memory quasi-Newton).
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        None
    }

    /// The Hessian of the Lagrangian `sigma * grad^2 f + sum_i lambda_i grad^2 g_i`, lower
    /// triangle, in the order of [`NlpProblem::hessian_structure`]. Only called when that
    /// returns `Some`.
    fn hessian_values(
        &mut self,
        _x: &[f64],
        _sigma: f64,
        _lambda: &[f64],
        _values: &mut [f64],
    ) -> EvalResult<()> {
        Err(EvalFailure::new("this problem provides no Hessian"))
    }

    /// Writes the starting multipliers (constraints `lambda`, lengths `m`; the variables'
    /// lower and upper bounds `z_lower`, `z_upper`, lengths `n`) and returns `true` for a warm
    /// start from them (the solver then sets Ipopt's `warm_start_init_point` to `yes` unless
    /// the options say otherwise); `false` (the default) leaves Ipopt's own initial
    /// multipliers. Signs as [`crate::nlp::SolveResult`] reports them.
    fn initial_multipliers(
        &self,
        _lambda: &mut [f64],
        _z_lower: &mut [f64],
        _z_upper: &mut [f64],
    ) -> bool {
        false
    }
}

/// `problem` started from given multipliers (a warm start, see
/// [`NlpProblem::initial_multipliers`]): every other method is `problem`'s own.
pub struct WithMultipliers<'a, P: ?Sized> {
    problem: &'a mut P,
    lambda: &'a [f64],
    z_lower: &'a [f64],
    z_upper: &'a [f64],
}

impl<'a, P: NlpProblem + ?Sized> WithMultipliers<'a, P> {
    /// `problem` with these starting multipliers; `None` when a length does not match the
    /// problem's (`m` for `lambda`, `n` for `z_lower` and `z_upper`).
    pub fn new(
        problem: &'a mut P,
        lambda: &'a [f64],
        z_lower: &'a [f64],
        z_upper: &'a [f64],
    ) -> Option<Self> {
        let (n, m) = (problem.num_variables(), problem.num_constraints());
        (lambda.len() == m && z_lower.len() == n && z_upper.len() == n).then_some(Self {
            problem,
            lambda,
            z_lower,
            z_upper,
        })
    }
}

impl<P: NlpProblem + ?Sized> NlpProblem for WithMultipliers<'_, P> {
    fn num_variables(&self) -> usize {
        self.problem.num_variables()
    }
    fn num_constraints(&self) -> usize {
        self.problem.num_constraints()
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.problem.variable_bounds(lower, upper);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.problem.constraint_bounds(lower, upper);
    }
    fn initial_point(&self, x: &mut [f64]) {
        self.problem.initial_point(x);
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.problem.objective(x)
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult<()> {
        self.problem.gradient(x, grad)
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        self.problem.constraints(x, g)
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.problem.jacobian_structure()
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult<()> {
        self.problem.jacobian_values(x, values)
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.problem.hessian_structure()
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> EvalResult<()> {
        self.problem.hessian_values(x, sigma, lambda, values)
    }
    fn initial_multipliers(
        &self,
        lambda: &mut [f64],
        z_lower: &mut [f64],
        z_upper: &mut [f64],
    ) -> bool {
        lambda.copy_from_slice(self.lambda);
        z_lower.copy_from_slice(self.z_lower);
        z_upper.copy_from_slice(self.z_upper);
        true
    }
}
