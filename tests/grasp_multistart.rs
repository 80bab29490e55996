//! The multi-start's runs as a library user sees them: a run whose user `J_P` term panics is
//! reported `failed` with the reason, and the runs after it in the same process carry on; a
//! run reports the cheapest feasible point it met, measured exactly.

use effopt::grasp::cost::{file_cost_terms, CostContext, PlacementCost};
use effopt::grasp::multistart::{self, MultistartSettings};
use effopt::grasp::problem::GraspProblem;
use effopt::io::{load_problem, Problem};
use effopt::nlp::Status;

fn example(name: &str) -> GraspProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap() {
        Problem::Grasp(p) => p,
        other => panic!("{name} is not a grasp problem: {other:?}"),
    }
}

/// A user term with a bug: it panics once the opening of object 0 passes a threshold.
struct Faulty {
    threshold: f64,
}

impl PlacementCost for Faulty {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        let gamma = ctx.x[ctx.layout.gamma(0)];
        assert!(
            gamma < self.threshold,
            "opening {gamma} out of the term's range"
        );
        0.0
    }
    fn add_gradient(&self, _: &CostContext<'_>, _: &mut [f64]) {}
}

#[test]
fn a_panicking_cost_term_fails_its_run_and_the_next_runs_carry_on() {
    let p = example("grasp-torque");
    let s = MultistartSettings::default();
    // Every opening is positive, so the term panics at the first evaluation.
    let faulty = multistart::run_isolated(&p, 0, &s, vec![Box::new(Faulty { threshold: 0.0 })]);
    assert_eq!(faulty.status, Status::Failed);
    let why = faulty.failure.as_deref().unwrap_or("");
    assert!(
        why.contains("panicked") && why.contains("out of the term's range"),
        "the reason names the panic: {why}"
    );
    assert!(faulty.cost.is_none());
    // The process-wide solver lock and Ipopt are fine afterwards: the same run solves.
    let healthy = multistart::run_isolated(&p, 0, &s, file_cost_terms(&p));
    assert_eq!(healthy.failure, None);
    assert_eq!(healthy.status, Status::Solved, "{healthy:?}");
    let again = multistart::run(&p, 0, &s);
    assert_eq!(
        (again.status, again.cost, &again.grasps),
        (healthy.status, healthy.cost, &healthy.grasps),
        "runs are deterministic in (seed, run)"
    );
}

/// Without the stall detection (`effopt::nlp::stall`) these runs zigzag to the iteration cap
/// and end on an infeasible side; with it they stop on a plateau at a feasible point.
#[test]
fn a_run_reports_a_feasible_point_and_its_exact_figures() {
    let p = example("grasp-nonconvex");
    let s = MultistartSettings::default();
    let mut solved = 0;
    for run in 0..3 {
        let o = multistart::run(&p, run, &s);
        solved += usize::from(o.status == Status::Solved);
        let tol = s.nlp.constraint_tolerance;
        if o.status == Status::Solved {
            assert!(
                o.is_feasible(tol),
                "run {run}: solved but {:?}",
                o.max_violation
            );
            assert!(o.grasps.iter().all(|g| g.quality.is_some()), "run {run}");
        }
        assert!(o.iterations < s.nlp.max_iterations, "run {run} hit the cap");
    }
    assert!(solved >= 1, "none of the first three runs is solved");
}
