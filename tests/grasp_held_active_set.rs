//! The re-solve with the grasp QPs' active sets held (`GraspSettings::hold_active_set`): a run
//! of the torque-robust auto example that the multi-start alone leaves `feasible` (its
//! Ipopt solve stopped by the plateau rule) ends `solved` with it, at Ipopt's
//! `Solve_Succeeded` on Problem (3.4), a cheaper point that passes the exact check and whose
//! KKT residuals are those of a converged point.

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

#[test]
fn a_plateau_run_ends_solved_with_the_active_sets_held() {
    let p = example("grasp-torque-auto");
    let plain = MultistartSettings::default();
    let mut held = MultistartSettings::default();
    held.nlp.hold_active_set = true;
    let before = multistart::run(&p, 10, &plain);
    assert_eq!(before.status, Status::Feasible, "{before:?}");
    assert_eq!(
        before.termination.ipopt.as_deref(),
        Some("User_Requested_Stop")
    );

    let after = multistart::run(&p, 10, &held);
    assert_eq!(after.status, Status::Solved, "{after:?}");
    assert_eq!(after.termination.ipopt.as_deref(), Some("Solve_Succeeded"));
    assert!(after.is_complete());
    let (b, a) = (before.cost.unwrap(), after.cost.unwrap());
    assert!(a <= b, "held re-solve {a} dearer than the run's point {b}");
    assert!(after.max_violation.unwrap() <= 1e-6);
    assert!(after.iterations > before.iterations);
    let dual = after
        .residuals
        .dual
        .expect("a converged point has multipliers");
    assert!(dual <= 1e-3, "dual residual {dual:e}");
    // Deterministic: the same run again gives the same design.
    let again = multistart::run(&p, 10, &held);
    assert_eq!(again.cost, after.cost);
}
