//! Tests of [`super::Solver`]: stops, warm starts.

use super::*;
use crate::nlp::problem::EvalResult;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// min sum (x_i - 1)^4 from 0, which takes Ipopt a few dozen iterations; the stop flag is
/// set by the `stop_at`-th evaluation of any kind (a Ctrl-C arriving then).
struct Quartic {
    /// Variables.
    n: usize,
    evaluations: usize,
    stop_at: usize,
    flag: Arc<AtomicBool>,
}

impl Quartic {
    fn count(&mut self) {
        self.evaluations += 1;
        if self.evaluations == self.stop_at {
            self.flag.store(true, Ordering::SeqCst);
        }
    }
}

impl NlpProblem for Quartic {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_constraints(&self) -> usize {
        0
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.fill(-10.0);
        u.fill(10.0);
    }
    fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(0.0);
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        self.count();
        Ok(x.iter().map(|v| (v - 1.0).powi(4)).sum())
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        self.count();
        for (g, v) in g.iter_mut().zip(x) {
            *g = 4.0 * (v - 1.0).powi(3);
        }
        Ok(())
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
        self.count();
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        Vec::new()
    }
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
        self.count();
        Ok(())
    }
}

/// min (x0 - 2)^2 + (x1 - 1)^2 s.t. x0^2 + x1^2 <= 1, x1 >= 0.1, from `start`: the
/// optimum is on the circle, both the row and (not) the bound in play.
struct Disk {
    start: [f64; 2],
}

impl NlpProblem for Disk {
    fn num_variables(&self) -> usize {
        2
    }
    fn num_constraints(&self) -> usize {
        1
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.copy_from_slice(&[f64::NEG_INFINITY, 0.1]);
        u.fill(f64::INFINITY);
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = f64::NEG_INFINITY;
        u[0] = 1.0;
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.copy_from_slice(&self.start);
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        Ok((x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2))
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        g[0] = 2.0 * (x[0] - 2.0);
        g[1] = 2.0 * (x[1] - 1.0);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        g[0] = x[0] * x[0] + x[1] * x[1];
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![(0, 0), (0, 1)]
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> EvalResult<()> {
        v[0] = 2.0 * x[0];
        v[1] = 2.0 * x[1];
        Ok(())
    }
}

#[test]
fn a_warm_start_from_an_optimums_multipliers_ends_within_a_few_iterations() {
    use crate::nlp::problem::WithMultipliers;
    let tight = || {
        SolverOptions::default()
            .tolerance(1e-10)
            .string("mu_strategy", "adaptive")
    };
    let cold = Solver::new(tight())
        .solve(&mut Disk { start: [0.0, 0.5] }, None)
        .unwrap();
    assert_eq!(cold.status, Status::Solved);
    let r = 1.0 / 5f64.sqrt();
    assert!((cold.x[0] - 2.0 * r).abs() < 1e-7 && (cold.x[1] - r).abs() < 1e-7);
    // The row's multiplier: grad f + lambda grad g = 0 at the optimum.
    let lambda = (2.0 - 2.0 * r) / (2.0 * r);
    assert!((cold.lambda[0] - lambda).abs() < 1e-6, "{}", cold.lambda[0]);
    assert!(cold.mu.is_finite() && cold.mu < 1e-8, "{}", cold.mu);
    // From the optimum: the primal point alone (Ipopt's own multipliers, mu = 0.1) takes
    // about as many iterations as from afar; with the multipliers and a matching mu, one
    // or two.
    let at = [cold.x[0], cold.x[1]];
    let primal = Solver::new(tight())
        .solve(&mut Disk { start: at }, None)
        .unwrap();
    let warm_options = tight()
        .number("mu_init", cold.mu)
        .number("warm_start_bound_push", 1e-9)
        .number("warm_start_slack_bound_push", 1e-9)
        .number("warm_start_mult_bound_push", 1e-9);
    let mut disk = Disk { start: at };
    let mut warm = WithMultipliers::new(&mut disk, &cold.lambda, &cold.z_lower, &cold.z_upper)
        .expect("lengths");
    let w = Solver::new(warm_options).solve(&mut warm, None).unwrap();
    assert_eq!(w.status, Status::Solved);
    assert!((w.x[0] - cold.x[0]).abs() < 1e-7 && (w.x[1] - cold.x[1]).abs() < 1e-7);
    assert!(w.iterations <= 2, "warm: {} iterations", w.iterations);
    assert!(
        primal.iterations >= w.iterations + 3,
        "primal {} warm {}",
        primal.iterations,
        w.iterations
    );
    // Lengths that do not match the problem's are refused.
    let mut disk = Disk { start: at };
    assert!(WithMultipliers::new(&mut disk, &[], &cold.z_lower, &cold.z_upper).is_none());
}

fn solve_stopped_at(stop_at: usize) -> (SolveResult, usize) {
    let flag = Arc::new(AtomicBool::new(false));
    let mut p = Quartic {
        n: 3,
        evaluations: 0,
        stop_at,
        flag: flag.clone(),
    };
    let options = SolverOptions::default().stop_when(move || flag.load(Ordering::SeqCst));
    let r = Solver::new(options).solve(&mut p, None).unwrap();
    (r, p.evaluations)
}

#[test]
fn a_stop_during_the_first_evaluation_ends_the_solve_before_any_iteration() {
    let (r, evaluations) = solve_stopped_at(1);
    assert_eq!(r.ipopt_status, IpoptStatus::UserRequestedStop);
    assert_eq!(r.status, Status::Interrupted);
    assert_eq!(r.iterations, 0);
    // Every callback after the stop failed at once, without evaluating.
    assert_eq!(evaluations, 1);
}

#[test]
fn a_stop_between_iterations_is_not_evaluated_past() {
    let (free, total) = solve_stopped_at(0);
    assert_eq!(free.status, Status::Solved);
    assert!(total > 40, "{total} evaluations");
    let (r, evaluations) = solve_stopped_at(20);
    assert_eq!(r.ipopt_status, IpoptStatus::UserRequestedStop);
    assert!(
        r.iterations < free.iterations,
        "{} {}",
        r.iterations,
        free.iterations
    );
    assert_eq!(evaluations, 20);
}

#[test]
fn a_stop_inside_a_factorization_of_the_ldl_ends_the_solve_there() {
    use crate::nlp::linear_solver::Choice;
    use std::sync::atomic::AtomicUsize;
    // 400 variables: a KKT system on the LDL^T library's sparse path, polled before each
    // pivot. The poll says stop from its 40th call on: before the first factorization
    // fewer than 10 callbacks have polled, and the factorization polls about 400 times.
    let polls = Arc::new(AtomicUsize::new(0));
    let counted = polls.clone();
    let options = SolverOptions::default()
        .linear_solver(Choice::Ldl)
        .stop_when(move || counted.fetch_add(1, Ordering::SeqCst) + 1 >= 40);
    let mut p = Quartic {
        n: 400,
        evaluations: 0,
        stop_at: 0,
        flag: Arc::new(AtomicBool::new(false)),
    };
    let r = Solver::new(options).solve(&mut p, None).unwrap();
    assert_eq!(r.linear_solver, LinearSolver::Ldl);
    assert_eq!(r.ipopt_status, IpoptStatus::UserRequestedStop);
    assert_eq!(r.status, Status::Interrupted);
    // Stopped inside the first factorization: only the starting point was evaluated (by
    // callbacks alone, 40 polls would have taken about 40 evaluations), no step was taken.
    assert!(p.evaluations < 10, "{} evaluations", p.evaluations);
    assert!(r.iterations <= 1, "{} iterations", r.iterations);
    assert!(r.x.iter().all(|&v| v == 0.0));
    // The hook went with the solve: a later one without a poll runs to the end and
    // never reaches the first one's poll.
    let before = polls.load(Ordering::SeqCst);
    let mut free = Quartic {
        n: 400,
        evaluations: 0,
        stop_at: 0,
        flag: Arc::new(AtomicBool::new(false)),
    };
    let options = SolverOptions::default().linear_solver(Choice::Ldl);
    let r = Solver::new(options).solve(&mut free, None).unwrap();
    assert_eq!(r.status, Status::Solved);
    assert_eq!(polls.load(Ordering::SeqCst), before);
}
