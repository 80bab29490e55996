//! Problems whose motion continuity (Eq. 2.1) alone determines (`contact::determined`): a
//! determined motion that violates ends `infeasible` before any solve with the family, step and
//! amount; a determined feasible one is `solved` without iterating; a step where no motion
//! meets continuity ends `infeasible` naming it; `check` reports each fact.

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn effopt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_effopt"))
        .args(args)
        .output()
        .expect("effopt runs")
}

fn data(name: &str) -> String {
    format!("tests/data/{name}.toml")
}

/// `solve FILE --out DIR --quiet --no-figures`: the exit code and solution.json.
fn solve(name: &str, dir: &Path) -> (Option<i32>, Value) {
    let out = dir.join(name);
    let o = effopt(&[
        "solve",
        &data(name),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
    ]);
    let text = std::fs::read_to_string(out.join("solution.json"))
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&o.stderr)));
    (o.status.code(), serde_json::from_str(&text).unwrap())
}

fn check_json(name: &str) -> Value {
    let o = effopt(&["check", "--json", &data(name)]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    match v {
        Value::Array(mut a) => a.remove(0),
        v => v,
    }
}

#[test]
fn a_determined_motion_that_penetrates_ends_infeasible_before_any_solve() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["determined-hex-spin", "determined-rocking"] {
        let (code, v) = solve(name, dir.path());
        assert_eq!(code, Some(3), "{name}: {v}");
        assert_eq!(v["status"], "infeasible", "{name}: {v}");
        assert_eq!(v["termination"]["rule"], "determined", "{name}: {v}");
        assert_eq!(v["termination"]["ipopt"], Value::Null, "{name}: {v}");
        assert_eq!(v["iterations"], 0, "{name}: {v}");
        let reason = v["reason"].as_str().unwrap();
        assert!(
            reason.contains("non-penetration (Eq. 2.2)") && reason.contains("at step"),
            "{name}: {reason}"
        );
        assert!(v["max_violation"].as_f64().unwrap() > 0.05, "{name}: {v}");
        // The written numbers describe the written point.
        let o = effopt(&[
            "verify",
            &data(name),
            dir.path()
                .join(name)
                .join("solution.json")
                .to_str()
                .unwrap(),
            "--json",
        ]);
        let report: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(
            report["mismatches"],
            serde_json::json!([]),
            "{name}: {report}"
        );
        assert_eq!(check_json(name)["motion_determined"], true, "{name}");
    }
}

#[test]
fn a_determined_feasible_follower_is_solved_without_iterating() {
    let dir = tempfile::tempdir().unwrap();
    let (code, v) = solve("determined-follower", dir.path());
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["status"], "solved", "{v}");
    assert_eq!(v["termination"]["rule"], "determined", "{v}");
    assert_eq!(v["iterations"], 0, "{v}");
    let o = effopt(&[
        "verify",
        &data("determined-follower"),
        dir.path()
            .join("determined-follower")
            .join("solution.json")
            .to_str()
            .unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    let c = check_json("determined-follower");
    assert_eq!(c["motion_determined"], true, "{c}");
    assert_eq!(c["over_determined"], false, "{c}");
}

#[test]
fn an_inconsistent_over_determined_problem_ends_infeasible_at_its_step() {
    let dir = tempfile::tempdir().unwrap();
    let (code, v) = solve("inconsistent-three-contacts", dir.path());
    assert_eq!(code, Some(3), "{v}");
    assert_eq!(v["status"], "infeasible", "{v}");
    assert_eq!(v["iterations"], 0, "{v}");
    let reason = v["reason"].as_str().unwrap();
    assert!(
        reason.contains("no motion meets continuity (Eq. 2.1) at step 3"),
        "{reason}"
    );
    let c = check_json("inconsistent-three-contacts");
    assert_eq!(c["over_determined"], true, "{c}");
    assert_eq!(c["continuity_inconsistent"]["step"], 3, "{c}");
    assert!(c["continuity_inconsistent"]["residual"].as_f64().unwrap() > 1e-3);
}

#[test]
fn with_free_dofs_the_test_says_nothing() {
    // The square slide: N_c = 2 < N_d = 3.
    let o = effopt(&["check", "--json", "problems/square-slide.toml"]);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let v = match v {
        Value::Array(mut a) => a.remove(0),
        v => v,
    };
    assert_eq!(v["motion_determined"], false, "{v}");
    assert_eq!(v["continuity_inconsistent"], Value::Null, "{v}");
    assert_eq!(v["no_motion"], Value::Null, "{v}");
}

#[test]
fn a_problem_whose_every_continuity_chain_penetrates_ends_infeasible_before_any_solve() {
    // A later step has several continuity roots (so every chain is searched,
    // `contact::determined::search`), and the root of step 1 puts the step-0 contact point
    // inside the square of step 1: the `NoMotion` verdict, not a solve.
    let dir = tempfile::tempdir().unwrap();
    let (code, v) = solve("no-motion-square", dir.path());
    assert_eq!(code, Some(3), "{v}");
    assert_eq!(v["status"], "infeasible", "{v}");
    assert_eq!(v["termination"]["rule"], "determined", "{v}");
    assert_eq!(v["iterations"], 0, "{v}");
    let reason = v["reason"].as_str().unwrap();
    assert!(
        reason.contains("every motion that meets continuity (Eq. 2.1) from the fixed start")
            && reason.contains("the deepest reaches step 1")
            && reason.contains("inside the object of step 1 (Eq. 2.2)"),
        "{reason}"
    );
    assert!(v["max_violation"].as_f64().unwrap() > 1e-2, "{v}");
    let c = check_json("no-motion-square");
    assert_eq!(c["motion_determined"], false, "{c}");
    assert_eq!(c["continuity_inconsistent"], Value::Null, "{c}");
    assert_eq!(c["no_motion"]["step"], 1, "{c}");
    assert!(c["no_motion"]["chains"].as_u64().unwrap() >= 1, "{c}");
    let why = c["no_motion"]["reason"].as_str().unwrap();
    assert!(why.contains("inside the object of step 1"), "{why}");
}
