//! The FFI boundary of the safe Ipopt layer: the buffers Ipopt hands to callbacks are zeroed
//! (an accumulating implementation gets exact results), every inconsistent problem is refused
//! with its own typed error before Ipopt sees it, a solve started inside a callback is an error
//! instead of a deadlock, and nothing Ipopt prints reaches stdout.

use std::sync::{Arc, Mutex};

use effopt::nlp::{
    BoundKind, EvalResult, IpoptStatus, NlpProblem, ProblemError, Solver, SolverError,
    SolverOptions, Status,
};

mod nlp_support;
use nlp_support::Hs071;

#[test]
fn an_accumulating_implementation_gets_the_exact_optimum() {
    let r = Solver::new(SolverOptions::default())
        .solve(&mut Hs071::accumulating(), None)
        .unwrap();
    assert_eq!(r.ipopt_status, IpoptStatus::SolveSucceeded);
    assert_eq!(r.status, Status::Solved);
    let rel = (r.objective - 17.014_017_3).abs() / 17.014_017_3;
    assert!(rel < 1e-6, "objective {} is {rel:e} off", r.objective);
    let expect = [1.0, 4.742_999_6, 3.821_149_9, 1.379_408_3];
    for (x, e) in r.x.iter().zip(expect) {
        assert!((x - e).abs() < 1e-5, "x = {:?}", r.x);
    }
    assert!((r.g[1] - 40.0).abs() < 1e-6, "g = {:?}", r.g);
    assert!(r.iterations < 30, "{} iterations", r.iterations);
}

/// `min sum (x_i - 1)^2  s.t.  x_0 + x_1 = 1` (when `m = 1`), with every part of its
/// definition settable; optionally solves another problem from inside its objective.
#[derive(Clone)]
struct Configurable {
    n: usize,
    m: usize,
    lower: f64,
    upper: f64,
    constraint_lower: f64,
    start: f64,
    jacobian: Vec<(usize, usize)>,
    hessian: Option<Vec<(usize, usize)>>,
    nest: bool,
    nested_errors: Vec<String>,
}

impl Default for Configurable {
    fn default() -> Self {
        Self {
            n: 2,
            m: 1,
            lower: -10.0,
            upper: 10.0,
            constraint_lower: 1.0,
            start: 0.0,
            jacobian: vec![(0, 0), (0, 1)],
            hessian: Some(vec![(0, 0), (1, 1)]),
            nest: false,
            nested_errors: Vec::new(),
        }
    }
}

impl NlpProblem for Configurable {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_constraints(&self) -> usize {
        self.m
    }
    fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.fill(self.lower);
        u.fill(self.upper);
    }
    fn constraint_bounds(&self, l: &mut [f64], u: &mut [f64]) {
        l.fill(self.constraint_lower);
        u.fill(1.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.fill(self.start);
    }
    fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
        if self.nest && self.nested_errors.is_empty() {
            let mut inner = Configurable::default();
            match Solver::new(SolverOptions::default()).solve(&mut inner, None) {
                Ok(r) => self.nested_errors.push(format!("no error: {:?}", r.status)),
                Err(e) => self.nested_errors.push(format!("{e:?}")),
            }
        }
        Ok(x.iter().map(|v| (v - 1.0).powi(2)).sum())
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        for (g, v) in g.iter_mut().zip(x) {
            *g = 2.0 * (v - 1.0);
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
        if self.m > 0 {
            g[0] = x[0] + x[1];
        }
        Ok(())
    }
    fn jacobian_structure(&self) -> Vec<(usize, usize)> {
        self.jacobian.clone()
    }
    fn jacobian_values(&mut self, _: &[f64], v: &mut [f64]) -> EvalResult<()> {
        v.fill(1.0);
        Ok(())
    }
    fn hessian_structure(&self) -> Option<Vec<(usize, usize)>> {
        self.hessian.clone()
    }
    fn hessian_values(&mut self, _: &[f64], s: f64, _: &[f64], v: &mut [f64]) -> EvalResult<()> {
        v.fill(2.0 * s);
        Ok(())
    }
}

fn problem_error(mut p: Configurable) -> ProblemError {
    match Solver::new(SolverOptions::default()).solve(&mut p, None) {
        Err(SolverError::InvalidProblem(e)) => e,
        other => panic!("expected an invalid problem, got {other:?}"),
    }
}

#[test]
fn the_configurable_problem_solves_when_consistent() {
    let r = Solver::new(SolverOptions::default())
        .solve(&mut Configurable::default(), None)
        .unwrap();
    assert_eq!(r.status, Status::Solved);
    assert!(
        (r.x[0] - 0.5).abs() < 1e-7 && (r.x[1] - 0.5).abs() < 1e-7,
        "{:?}",
        r.x
    );
}

#[test]
fn each_bad_definition_is_refused_with_its_own_error() {
    let base = Configurable::default;
    assert_eq!(
        problem_error(Configurable { n: 0, ..base() }),
        ProblemError::NoVariables
    );
    assert_eq!(
        problem_error(Configurable {
            jacobian: vec![],
            ..base()
        }),
        ProblemError::EmptyJacobian { constraints: 1 }
    );
    assert_eq!(
        problem_error(Configurable {
            jacobian: vec![(0, 0), (1, 1)],
            ..base()
        }),
        ProblemError::JacobianEntryOutOfRange {
            entry: 1,
            row: 1,
            col: 1,
            rows: 1,
            cols: 2
        }
    );
    assert_eq!(
        problem_error(Configurable { m: 0, ..base() }),
        ProblemError::JacobianEntryOutOfRange {
            entry: 0,
            row: 0,
            col: 0,
            rows: 0,
            cols: 2
        }
    );
    assert_eq!(
        problem_error(Configurable {
            hessian: Some(vec![(0, 0), (0, 1)]),
            ..base()
        }),
        ProblemError::HessianEntryOutOfRange {
            entry: 1,
            row: 0,
            col: 1,
            n: 2
        }
    );
    assert!(matches!(
        problem_error(Configurable {
            upper: f64::NAN,
            ..base()
        }),
        ProblemError::NonFiniteBound {
            kind: BoundKind::Variable,
            index: 0,
            lower: false,
            ..
        }
    ));
    assert!(matches!(
        problem_error(Configurable {
            constraint_lower: f64::INFINITY,
            ..base()
        }),
        ProblemError::NonFiniteBound {
            kind: BoundKind::Constraint,
            lower: true,
            ..
        }
    ));
    assert_eq!(
        problem_error(Configurable {
            lower: 3.0,
            upper: 2.0,
            ..base()
        }),
        ProblemError::CrossedBounds {
            kind: BoundKind::Variable,
            index: 0,
            lower: 3.0,
            upper: 2.0
        }
    );
    assert_eq!(
        problem_error(Configurable {
            constraint_lower: 2.0,
            ..base()
        }),
        ProblemError::CrossedBounds {
            kind: BoundKind::Constraint,
            index: 0,
            lower: 2.0,
            upper: 1.0
        }
    );
    assert!(matches!(
        problem_error(Configurable {
            start: f64::NAN,
            ..base()
        }),
        ProblemError::NonFiniteStart { index: 0, .. }
    ));
    // The message names what is wrong.
    let e = SolverError::from(problem_error(Configurable {
        lower: 3.0,
        upper: 2.0,
        ..base()
    }));
    assert_eq!(
        e.to_string(),
        "invalid problem definition: variable 0 has its lower bound 3 above its upper bound 2"
    );
}

#[test]
fn a_solve_inside_a_callback_is_an_error_not_a_deadlock() {
    let mut outer = Configurable {
        nest: true,
        ..Default::default()
    };
    let r = Solver::new(SolverOptions::default())
        .solve(&mut outer, None)
        .unwrap();
    assert_eq!(outer.nested_errors, vec!["NestedSolve".to_owned()]);
    // The outer solve is unharmed, and a solve afterwards on this thread works.
    assert_eq!(r.status, Status::Solved);
    let r = Solver::new(SolverOptions::default())
        .solve(&mut Configurable::default(), None)
        .unwrap();
    assert_eq!(r.status, Status::Solved);
}

/// Runs library solves, quiet and verbose (with a per-solver sink and with the process-wide
/// one), in a child process (this test binary again), and checks that the child's stdout holds
/// nothing but its marker while the sinks received Ipopt's iteration table.
#[test]
fn ipopt_output_goes_to_the_log_sink_never_to_stdout() {
    if std::env::var_os("EFFOPT_FFI_STDOUT_CHILD").is_some() {
        let quiet = Solver::new(SolverOptions::default())
            .solve(&mut Hs071::accumulating(), None)
            .unwrap();
        assert_eq!(quiet.status, Status::Solved);
        let lines = Arc::new(Mutex::new(Vec::<String>::new()));
        let sink_lines = Arc::clone(&lines);
        let verbose = Solver::new(SolverOptions::default().verbose(true))
            .with_log_sink(Arc::new(move |l: &str| {
                sink_lines.lock().unwrap().push(l.to_owned())
            }))
            .solve(&mut Hs071::accumulating(), None)
            .unwrap();
        assert_eq!(verbose.status, Status::Solved);
        let lines = lines.lock().unwrap().clone();
        assert!(lines.iter().any(|l| l.starts_with("iter")), "{lines:?}");
        assert!(lines
            .iter()
            .any(|l| l.contains("EXIT: Optimal Solution Found")));
        eprintln!("child sink lines: {}", lines.len());
        let global = Arc::new(Mutex::new(0usize));
        let count = Arc::clone(&global);
        effopt::nlp::set_log_sink(Some(Arc::new(move |_: &str| {
            *count.lock().unwrap() += 1;
        })));
        Solver::new(SolverOptions::default().integer("print_level", 3))
            .solve(&mut Hs071::accumulating(), None)
            .unwrap();
        effopt::nlp::set_log_sink(None);
        assert!(*global.lock().unwrap() > 0);
        // Without any sink the text is dropped.
        Solver::new(SolverOptions::default().verbose(true))
            .solve(&mut Hs071::accumulating(), None)
            .unwrap();
        println!("FFI-CHILD-STDOUT-MARKER");
        return;
    }
    let o = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "ipopt_output_goes_to_the_log_sink_never_to_stdout",
            "--nocapture",
            "--test-threads=1",
            "-q",
        ])
        .env("EFFOPT_FFI_STDOUT_CHILD", "1")
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(err.contains("child sink lines: "), "{err}");
    let rest = out.replace("FFI-CHILD-STDOUT-MARKER", "");
    assert!(out.contains("FFI-CHILD-STDOUT-MARKER"), "{out}");
    for word in ["iter", "Ipopt", "EXIT", "objective", "***"] {
        assert!(!rest.contains(word), "`{word}` on stdout:\n{out}");
    }
}
