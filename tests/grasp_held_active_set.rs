//! The re-solve with the grasp QPs' active sets held (`GraspSettings::hold_active_set`): a run
//! of the torque-robust auto example that the multi-start alone leaves `feasible` (its
//! Ipopt solve stopped by the plateau rule) ends `solved` with it, at Ipopt's
//! `Solve_Succeeded` on Problem (3.4), a cheaper point that passes the exact check and whose
//! KKT residuals are those of a converged point; a run whose first held answer lies on
//! another piece of the grasp metric (other active sets) is re-solved with those held, and its
//! third held solve gives a `solved` design cheaper than the run's own.

use effopt::grasp::multistart::{self, HeldVerdict, MultistartSettings};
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

    assert_eq!(before.held, None);

    let after = multistart::run(&p, 10, &held);
    assert_eq!(after.status, Status::Solved, "{after:?}");
    let report = after.held.as_ref().expect("the re-solve ran");
    assert_eq!(report.verdict, HeldVerdict::Accepted { round: 1 });
    assert_eq!(after.iterations, before.iterations + report.iterations);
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

#[test]
fn a_held_answer_on_another_piece_is_re_solved_with_its_active_sets() {
    let p = example("grasp-torque-auto");
    let plain = MultistartSettings::default();
    let mut held = MultistartSettings::default();
    held.nlp.hold_active_set = true;
    let before = multistart::run(&p, 12, &plain);
    assert_eq!(before.status, Status::Feasible, "{before:?}");
    let after = multistart::run(&p, 12, &held);
    assert_eq!(after.status, Status::Solved, "{after:?}");
    assert_eq!(
        after.held.as_ref().map(|h| h.verdict.clone()),
        Some(HeldVerdict::Accepted { round: 3 })
    );
    let (b, a) = (before.cost.unwrap(), after.cost.unwrap());
    assert!(
        a < b,
        "held re-solve {a} not cheaper than the run's point {b}"
    );
    assert!(after.is_complete());
    assert!(after.max_violation.unwrap() <= 1e-6);
}

/// `effopt solve --hold-active-set` hands the re-solve to its workers: the torque-robust auto
/// file's best design, `feasible` without it, is the `solved` run 12.
#[test]
fn the_command_line_switch_reaches_the_workers() {
    let out = std::env::temp_dir().join(format!("effopt-held-cli-{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_effopt"))
        .args([
            "solve",
            "--jobs",
            "2",
            "--hold-active-set",
            "--no-figures",
            "-q",
            "-o",
        ])
        .arg(&out)
        .arg(format!(
            "{}/problems/grasp-torque-auto.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .status()
        .unwrap();
    assert!(status.success(), "{status:?}");
    let text = std::fs::read_to_string(out.join("solution.json")).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let best = &v["solutions"][0];
    assert_eq!(best["status"], "solved", "{best}");
    assert_eq!(best["run"], 12, "{best}");
}
