//! The multi-start's runs as a library user sees them: a run whose user `J_P` term panics is
//! reported `failed` with the reason, and the runs after it in the same process carry on; a
//! run reports the cheapest feasible point it met, measured exactly.

use effopt::grasp::cost::{file_cost_terms, CostContext, PlacementCost};
use effopt::grasp::multistart::{self, MultistartSettings};
use effopt::grasp::problem::GraspProblem;
use effopt::io::{load_problem, Problem};
use effopt::nlp::{Status, StopRule};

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
    assert!(healthy.status.is_usable(), "{healthy:?}");
    let again = multistart::run(&p, 0, &s);
    assert_eq!(
        (again.status, again.cost, &again.grasps),
        (healthy.status, healthy.cost, &healthy.grasps),
        "runs are deterministic in (seed, run)"
    );
}

/// The first runs of the non-convex example, whatever rule ends them (a plateau, Ipopt's own
/// test, or the iteration cap on a run that keeps improving slowly): a usable run reports a point
/// that meets the exact check with a quality per object, and the status follows the rule: only
/// Ipopt's own tolerance earns `solved`, a capped run is at best `feasible`. (The stall
/// detector's plateau and no-step rules have their own unit tests in `effopt::nlp::stall`.)
#[test]
fn a_run_reports_a_feasible_point_and_its_exact_figures() {
    let p = example("grasp-nonconvex");
    let s = MultistartSettings::default();
    let mut usable = 0;
    let tol = s.nlp.constraint_tolerance * effopt::grasp::scale::Scale::of(&p).length;
    for run in 0..3 {
        let o = multistart::run(&p, run, &s);
        usable += usize::from(o.is_usable());
        if o.is_usable() {
            assert!(
                o.max_violation.is_some_and(|v| v <= tol),
                "run {run}: {} but {:?}",
                o.status,
                o.max_violation
            );
            assert!(o.grasps.iter().all(|g| g.quality.is_some()), "run {run}");
            assert!(o.cost.is_some_and(f64::is_finite), "run {run}");
        }
        assert!(o.iterations <= s.nlp.max_iterations, "run {run}");
        if o.status == Status::Solved {
            assert_eq!(o.termination.rule, StopRule::Tolerance, "run {run}");
        }
        if o.termination.rule == StopRule::IterationLimit {
            assert_ne!(o.status, Status::Solved, "run {run}");
            assert_eq!(o.iterations, s.nlp.max_iterations, "run {run}");
        }
    }
    assert!(usable >= 1, "none of the first three runs is usable");
}

/// One real run of the torque example and copies of it made into other designs.
fn designs() -> multistart::RunOutcome {
    let p = example("grasp-torque");
    let o = multistart::run(&p, 0, &MultistartSettings::default());
    assert!(o.is_complete(), "{o:?}");
    o
}

fn moved(o: &multistart::RunOutcome, run: usize, cost: f64) -> multistart::RunOutcome {
    let mut c = o.clone();
    c.run = run;
    c.cost = Some(cost);
    c.grasps[0].effector.x += 0.1 * (run as f64) * c.grasps[0].opening;
    c
}

/// The jawless-best case: a cheaper design whose jaws could not be built ranks after every
/// complete one, and says why.
#[test]
fn a_jawless_design_ranks_after_every_complete_one() {
    let o = designs();
    let cost = o.cost.unwrap();
    let mut jawless = moved(&o, 1, cost * 0.5);
    jawless.jaws = None;
    jawless.jaw_error = Some("no jaw polygons: not simple".into());
    let complete = moved(&o, 2, cost * 2.0);
    let kept = multistart::best(vec![jawless, complete, o.clone()], 3);
    let runs: Vec<usize> = kept.iter().map(|k| k.run).collect();
    assert_eq!(runs, [0, 2, 1]);
    let file = multistart::select(&kept, 3);
    assert!(file.solutions[0].is_usable());
    let last = &file.solutions[2];
    assert!(!last.complete && !last.is_usable());
    assert!(last.reason.as_deref().unwrap().contains("not simple"));
    assert_eq!(file.usable_best().map(|b| b.run), Some(0));
}

/// Usable designs rank first: a cheaper `not_converged` design does not make the best one
/// unusable (which exited 3 although usable grippers existed).
#[test]
fn usable_designs_rank_before_a_cheaper_not_converged_one() {
    let o = designs();
    let mut worse = moved(&o, 1, o.cost.unwrap() * 0.1);
    worse.status = Status::NotConverged;
    let file = multistart::select(&[worse, o.clone()], 2);
    assert_eq!(file.solutions[0].run, 0);
    assert!(file.usable_best().is_some());
    assert_eq!(file.solutions[1].status, Status::NotConverged);
}

/// Identical designs (the same configuration within tolerance) are kept once.
#[test]
fn identical_designs_are_kept_once() {
    let o = designs();
    let mut twin = o.clone();
    twin.run = 7;
    twin.grasps[0].effector.x += 1e-7 * twin.grasps[0].opening;
    let other = moved(&o, 3, o.cost.unwrap() * 1.5);
    let kept = multistart::best(vec![twin, o.clone(), other], 3);
    let runs: Vec<usize> = kept.iter().map(|k| k.run).collect();
    assert_eq!(runs, [0, 3], "the twin of run 0 is left out");
}
