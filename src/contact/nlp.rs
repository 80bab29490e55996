//! Problem (2.3) assembled as an [`NlpProblem`] for either parameterization.
//!
//! One evaluation per distinct `x`: the layout maps `x` to the state, then every constraint
//! family (including all signed-distance queries against the composites) is evaluated with its
//! partials and cached; `f`, `grad f`, `g` and the Jacobian at that `x` all read the cache.
//! The Jacobian is assembled row by row in a preallocated dense scratch row (only the row's
//! declared columns are touched), so evaluation allocates nothing. No Hessian is provided:
//! Ipopt uses its limited-memory quasi-Newton approximation.

use std::sync::Arc;

use crate::contact::constraints::{Constraints, Violations};
use crate::contact::costs::{builtin, CostContext, CostFunction, StateGradient};
use crate::contact::guess::{dof_list, initial_poses, with_path_lengths};
use crate::contact::kinematics::Kinematics;
use crate::contact::layout::{
    num_state, FullLayout, Layout, LayoutError, ReducedLayout, ReducedOptions, State,
};
use crate::contact::problem::{ContactProblem, Parameterization};
use crate::contact::ContactError;
use crate::geometry::composite::SdfSettings;
use crate::nlp::{EvalFailure, EvalResult, NlpProblem};

/// How to build the NLP.
#[derive(Debug, Clone, PartialEq)]
pub struct NlpSettings {
    /// The parameterization; `Auto` resolves with [`resolve_parameterization`].
    pub parameterization: Parameterization,
    /// Settings of the reduced parameterization (also used by the projection of the guess).
    pub reduced: ReducedOptions,
    /// Make the initial guess continuity-feasible (see the `contact::guess` module).
    pub project_initial_guess: bool,
    /// Signed-distance settings of the non-penetration and obstacle rows. Default exact
    /// ([`SdfSettings::default`]).
    pub sdf: SdfSettings,
}

impl Default for NlpSettings {
    fn default() -> Self {
        Self {
            parameterization: Parameterization::Auto,
            reduced: ReducedOptions::default(),
            project_initial_guess: true,
            sdf: SdfSettings::default(),
        }
    }
}

/// The parameterization `Auto` means for a problem (chosen from solves of the nine example
/// runs in `problems/`, N_t = 20, default settings):
///
/// - reduced when `N_d > N_c >= 2` (the thesis's choice for `N_d = 3, N_c = 2`): two or more
///   contacts make a continuity-feasible motion hard to find, and the reduced parameterization
///   satisfies continuity exactly at every iterate (the jar openers solve in ~65 iterations
///   reduced and do not converge in 1000 full; the screwdriver solves either way);
/// - full otherwise: with one contact continuity is easy to meet, and the full
///   parameterization keeps the Jacobian sparse and the steps decoupled (direct collocation),
///   where the reduced one couples every step to all earlier ones (single shooting): pickup 1
///   solves in 554 iterations full and not in 3000 reduced, pickup 2 in 539 full against
///   2196 reduced. `N_d = N_c` leaves the reduced
///   problem without free variables, and `N_d < N_c` cannot be reduced at all.
///
/// [`crate::contact::solve`] additionally retries an `Auto` solve that did not end `solved`
/// in the other parameterization, warm-started from the first attempt's motion.
pub fn resolve_parameterization(problem: &ContactProblem, p: Parameterization) -> Parameterization {
    match p {
        Parameterization::Auto => {
            let n_c = problem.num_contacts();
            if problem.effector.dofs.count() > n_c && n_c >= 2 {
                Parameterization::Reduced
            } else {
                Parameterization::Full
            }
        }
        other => other,
    }
}

/// The contact-trajectory NLP.
pub struct ContactNlp<'p> {
    problem: &'p ContactProblem,
    layout: Layout,
    constraints: Constraints,
    costs: Vec<(f64, Box<dyn CostFunction>)>,
    extra: Vec<(f64, &'p dyn CostFunction)>,
    x0: Vec<f64>,
    cached_x: Vec<f64>,
    valid: bool,
    grad_z: Vec<f64>,
    row_start: Vec<usize>,
    cols: Vec<usize>,
    row_buf: Vec<f64>,
}

impl<'p> ContactNlp<'p> {
    /// Builds the NLP of `problem` with the built-in cost terms plus `extra` (weighted user
    /// terms).
    ///
    /// # Errors
    /// [`ContactError::InitialGuessLength`] for a malformed `initial_guess`,
    /// [`ContactError::Layout`] when the reduced parameterization cannot be built.
    pub fn new(
        problem: &'p ContactProblem,
        settings: &NlpSettings,
        extra: Vec<(f64, &'p dyn CostFunction)>,
    ) -> Result<Self, ContactError> {
        let kin = Arc::new(Kinematics::new(problem));
        let n_t = problem.num_intervals();
        let n_c = problem.num_contacts();
        let dofs = dof_list(problem);
        let start = problem.effector.start;
        let fix_start = problem.effector.fix_start;
        let guess = initial_poses(problem).ok_or(ContactError::InitialGuessLength {
            expected: n_t + 1,
            got: problem.solver.initial_guess.as_ref().map_or(0, |g| g.len()),
        })?;
        let param = resolve_parameterization(problem, settings.parameterization);
        let (layout, x0) = match param {
            Parameterization::Reduced => {
                if dofs.len() == n_c && fix_start {
                    return Err(ContactError::Layout(LayoutError::NoFreeVariables {
                        n_d: dofs.len(),
                        n_c,
                    }));
                }
                let (l, x) = ReducedLayout::new(
                    kin.clone(),
                    &dofs,
                    start,
                    fix_start,
                    &guess,
                    &settings.reduced,
                )?;
                (Layout::Reduced(l), x)
            }
            _ => {
                let mut state: State = with_path_lengths(&kin, guess.clone());
                if settings.project_initial_guess && dofs.len() >= n_c {
                    if let Ok((l, _)) = ReducedLayout::new(
                        kin.clone(),
                        &dofs,
                        start,
                        fix_start,
                        &guess,
                        &settings.reduced,
                    ) {
                        state = l.state().clone();
                    }
                }
                let l = FullLayout::new(&dofs, fix_start, state.clone());
                let x = l.x_of(&state);
                (Layout::Full(l), x)
            }
        };
        let constraints = Constraints::new(problem, kin, layout.is_full(), settings.sdf);
        let costs = problem
            .cost
            .iter()
            .map(|t| (t.weight, builtin(&t.kind)))
            .collect();
        // The Jacobian's structure: per row, the union of the columns of every state entry
        // it can depend on.
        let nx = layout.num_variables();
        let mut mark = vec![usize::MAX; nx];
        let mut row_start = Vec::with_capacity(constraints.len() + 1);
        let mut cols = Vec::new();
        let mut scratch = Vec::new();
        for r in 0..constraints.len() {
            row_start.push(cols.len());
            constraints.structure_z(r, |z| {
                scratch.clear();
                layout.z_columns(z, &mut scratch);
                for &j in &scratch {
                    if mark[j] != r {
                        mark[j] = r;
                        cols.push(j);
                    }
                }
            });
            let start = *row_start.last().unwrap_or(&0);
            cols[start..].sort_unstable();
        }
        row_start.push(cols.len());
        let nz = num_state(n_t, n_c);
        Ok(Self {
            problem,
            layout,
            constraints,
            costs,
            extra,
            x0,
            cached_x: Vec::new(),
            valid: false,
            grad_z: vec![0.0; nz],
            row_start,
            cols,
            row_buf: vec![0.0; nx],
        })
    }

    /// The parameterization in use.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The starting point.
    pub fn initial_x(&self) -> &[f64] {
        &self.x0
    }

    /// Evaluates everything at `x` unless it is cached.
    ///
    /// # Errors
    /// An [`EvalFailure`] when the reduced continuity solve fails at `x`.
    pub fn evaluate(&mut self, x: &[f64]) -> EvalResult<()> {
        if self.valid && self.cached_x.as_slice() == x {
            return Ok(());
        }
        self.valid = false;
        self.layout
            .set_x(x)
            .map_err(|e| EvalFailure::new(e.to_string()))?;
        self.constraints.eval(self.layout.state());
        self.cached_x.clear();
        self.cached_x.extend_from_slice(x);
        self.valid = true;
        Ok(())
    }

    /// The state at the last evaluated `x`.
    pub fn state(&self) -> &State {
        self.layout.state()
    }

    /// The worst violation of each family at the last evaluated `x`.
    pub fn violations(&self) -> Violations {
        self.constraints.violations(self.layout.state())
    }

    fn cost_value(&self) -> f64 {
        let ctx = CostContext::new(self.problem, self.layout.state(), &self.constraints);
        let mut v = 0.0;
        for (w, t) in &self.costs {
            v += w * t.value(&ctx);
        }
        for (w, t) in &self.extra {
            v += w * t.value(&ctx);
        }
        v
    }
}

impl NlpProblem for ContactNlp<'_> {
    fn num_variables(&self) -> usize {
        self.layout.num_variables()
    }

    fn num_constraints(&self) -> usize {
        self.constraints.len()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.fill(f64::NEG_INFINITY);
        upper.fill(f64::INFINITY);
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        self.constraints.bounds(lower, upper);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.x0);
    }

    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.evaluate(x)?;
        Ok(self.cost_value())
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> EvalResult<()> {
        self.evaluate(x)?;
        self.grad_z.fill(0.0);
        let n_t = self.problem.num_intervals();
        {
            let ctx = CostContext::new(self.problem, self.layout.state(), &self.constraints);
            for (w, t) in &self.costs {
                t.gradient(&ctx, &mut StateGradient::new(&mut self.grad_z, n_t, *w));
            }
            for (w, t) in &self.extra {
                t.gradient(&ctx, &mut StateGradient::new(&mut self.grad_z, n_t, *w));
            }
        }
        self.layout.pullback(&self.grad_z, grad);
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        self.evaluate(x)?;
        g.copy_from_slice(&self.constraints.values);
        Ok(())
    }

    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        let mut s = Vec::with_capacity(self.cols.len());
        for r in 0..self.constraints.len() {
            for &c in &self.cols[self.row_start[r]..self.row_start[r + 1]] {
                s.push((r, c));
            }
        }
        s
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> EvalResult<()> {
        self.evaluate(x)?;
        for r in 0..self.constraints.len() {
            let (a, b) = (self.row_start[r], self.row_start[r + 1]);
            let cols = &self.cols[a..b];
            for &c in cols {
                self.row_buf[c] = 0.0;
            }
            let layout = &self.layout;
            let buf = &mut self.row_buf;
            self.constraints.partials[r].for_each(|z, v| layout.add_z(z, v, buf));
            for (out, &c) in values[a..b].iter_mut().zip(cols) {
                *out = self.row_buf[c];
            }
        }
        Ok(())
    }
}
