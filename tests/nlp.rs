//! The safe Ipopt layer: HS071, derivative checking, panics, observers, failed evaluations and
//! solves from several threads.

use effopt::nlp::check::{check_problem, CheckOptions};
use effopt::nlp::{
    EvalFailure, EvalResult, IpoptStatus, IterationInfo, NlpProblem, ObserverAction, Solver,
    SolverError, SolverOptions, Status,
};

mod nlp_support;
use nlp_support::{assert_hs071_optimum, Hs071};

#[test]
fn hs071_with_exact_hessian() {
    let mut p = Hs071 {
        exact_hessian: true,
        ..Default::default()
    };
    let r = Solver::new(SolverOptions::default())
        .solve(&mut p, None)
        .unwrap();
    assert_eq!(r.ipopt_status, IpoptStatus::SolveSucceeded);
    assert_eq!(r.status, Status::Solved);
    assert_hs071_optimum(r.objective);
    assert!(
        r.iterations > 0 && r.iterations < 50,
        "{} iterations",
        r.iterations
    );
    assert!((r.g[1] - 40.0).abs() < 1e-6);
}

#[test]
fn hs071_with_limited_memory() {
    let mut p = Hs071::default();
    let r = Solver::new(SolverOptions::default())
        .solve(&mut p, None)
        .unwrap();
    assert_eq!(r.status, Status::Solved);
    assert_hs071_optimum(r.objective);
}

#[test]
fn derivative_checker_passes_hs071_and_catches_faults() {
    let x = [1.3, 4.1, 3.7, 1.9];
    let opts = CheckOptions::default();
    assert!(check_problem(&mut Hs071::default(), &x, &opts).passed());

    let wrong = check_problem(
        &mut Hs071 {
            wrong_jacobian_entry: true,
            ..Default::default()
        },
        &x,
        &opts,
    );
    assert!(!wrong.passed());
    assert_eq!(wrong.jacobian.failure_count, 1);
    assert_eq!(
        (
            wrong.jacobian.failures[0].row,
            wrong.jacobian.failures[0].col
        ),
        (0, 2)
    );

    let missing = check_problem(
        &mut Hs071 {
            drop_jacobian_entry: true,
            ..Default::default()
        },
        &x,
        &opts,
    );
    assert!(!missing.passed());
    assert_eq!(missing.jacobian.missing.len(), 1);
    assert_eq!(
        (
            missing.jacobian.missing[0].row,
            missing.jacobian.missing[0].col
        ),
        (1, 3)
    );
}

#[test]
fn a_panicking_callback_ends_the_solve_with_an_error() {
    let mut p = Hs071 {
        panic_in_objective: true,
        ..Default::default()
    };
    let err = Solver::new(SolverOptions::default())
        .solve(&mut p, None)
        .unwrap_err();
    match err {
        SolverError::CallbackPanicked(msg) => assert!(msg.contains("deliberate panic"), "{msg}"),
        other => panic!("unexpected error {other:?}"),
    }
    // The process survived, and the solver still works afterwards.
    let r = Solver::new(SolverOptions::default())
        .solve(&mut Hs071::default(), None)
        .unwrap();
    assert_eq!(r.status, Status::Solved);
}

#[test]
fn an_observer_can_stop_the_solve() {
    let mut seen = Vec::new();
    let mut observer = |info: &IterationInfo| {
        seen.push(info.iteration);
        if info.iteration >= 3 {
            ObserverAction::Stop
        } else {
            ObserverAction::Continue
        }
    };
    let r = Solver::new(SolverOptions::default())
        .solve(&mut Hs071::default(), Some(&mut observer))
        .unwrap();
    assert_eq!(r.ipopt_status, IpoptStatus::UserRequestedStop);
    assert_eq!(r.status, Status::Interrupted);
    assert_eq!(r.iterations, 3);
    assert_eq!(seen, vec![0, 1, 2, 3]);
}

#[test]
fn an_unknown_option_is_an_error_that_names_it() {
    let err = Solver::new(SolverOptions::default().number("no_such_option", 1.0))
        .solve(&mut Hs071::default(), None)
        .unwrap_err();
    assert!(err.to_string().contains("no_such_option"), "{err}");
    let err = Solver::new(SolverOptions::default().string("mu_strategy", "bogus"))
        .solve(&mut Hs071::default(), None)
        .unwrap_err();
    assert!(err.to_string().contains("mu_strategy"), "{err}");
}

/// min (x - 2)^2 + 0.1 x^4 on [-5, 5] from x = -4.5, but the objective is NaN for x > 2.5 (and
/// its gradient fails there): the first quasi-Newton steps overshoot into that region, and Ipopt
/// must backtrack out of it and converge to the minimizer below 2.5.
struct NanRegion {
    failures: usize,
}

impl NlpProblem for NanRegion {
    fn num_variables(&self) -> usize {
        1
    }
    fn num_constraints(&self) -> usize {
        0
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l[0] = -5.0;
        u[0] = 5.0;
    }
    fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
    fn initial_point(&self, x: &mut [f64]) {
        x[0] = -4.5;
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        if x[0] > 2.5 {
            self.failures += 1;
            return Ok(f64::NAN);
        }
        Ok((x[0] - 2.0).powi(2) + 0.1 * x[0].powi(4))
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        if x[0] > 2.5 {
            return Err(EvalFailure::new("undefined here"));
        }
        g[0] = 2.0 * (x[0] - 2.0) + 0.4 * x[0].powi(3);
        Ok(())
    }
    fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        vec![]
    }
    fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
        Ok(())
    }
}

#[test]
fn nan_evaluations_make_ipopt_backtrack() {
    let mut p = NanRegion { failures: 0 };
    let r = Solver::new(SolverOptions::default())
        .solve(&mut p, None)
        .unwrap();
    assert_eq!(r.status, Status::Solved);
    // The minimizer of (x-2)^2 + 0.1 x^4: 2(x-2) + 0.4 x^3 = 0.
    let x = r.x[0];
    assert!((2.0 * (x - 2.0) + 0.4 * x.powi(3)).abs() < 1e-6, "x = {x}");
    assert!(
        p.failures > 0,
        "the NaN region was never hit; the test does not test anything"
    );
}

#[test]
fn solves_from_two_threads_at_once_are_both_right() {
    let handles: Vec<_> = (0..2)
        .map(|t| {
            std::thread::spawn(move || {
                (0..10)
                    .map(|i| {
                        let mut p = Hs071 {
                            exact_hessian: (t + i) % 2 == 0,
                            ..Default::default()
                        };
                        Solver::new(SolverOptions::default())
                            .solve(&mut p, None)
                            .unwrap()
                            .objective
                    })
                    .collect::<Vec<f64>>()
            })
        })
        .collect();
    for h in handles {
        for objective in h.join().unwrap() {
            assert_hs071_optimum(objective);
        }
    }
}

/// HS071 with MUMPS and with effopt's LDLᵀ (Ipopt's MA27 interface): same iterate, same
/// iterations, and the result names the solver used.
#[test]
fn hs071_agrees_between_linear_solvers() {
    use effopt::nlp::linear_solver::{Choice, LinearSolver};
    for exact_hessian in [true, false] {
        let solve = |choice| {
            let mut p = Hs071 {
                exact_hessian,
                ..Default::default()
            };
            Solver::new(SolverOptions::default().linear_solver(choice))
                .solve(&mut p, None)
                .unwrap()
        };
        let (mumps, ldl) = (solve(Choice::Mumps), solve(Choice::Ldl));
        assert_eq!(mumps.linear_solver, LinearSolver::Mumps);
        assert_eq!(ldl.linear_solver, LinearSolver::Ldl);
        assert_eq!(ldl.status, Status::Solved);
        assert_hs071_optimum(ldl.objective);
        assert_eq!(mumps.iterations, ldl.iterations);
        for (a, b) in mumps.x.iter().zip(&ldl.x) {
            assert!((a - b).abs() < 1e-8, "{:?} vs {:?}", mumps.x, ldl.x);
        }
    }
}
