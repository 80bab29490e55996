//! `effopt verify` recomputes every number a solution reports and checks every kept design:
//! tampered objectives, costs, qualities, violations and kept designs are caught (exit 3), a
//! solution of another shape is refused (exit 2), and the summary's largest violation agrees
//! with the rows it sits under.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// The first two objects of the compact example, 3 runs, keep 3.
fn small_grasp(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string("problems/grasp-compact.toml").unwrap();
    let head = &text[..text.find("[[objects]]").unwrap()];
    let objects: Vec<&str> = text.split("[[objects]]").skip(1).take(2).collect();
    let text = format!("{head}[[objects]]{}[[objects]]{}", objects[0], objects[1])
        .replace("restarts = 195", "restarts = 3")
        .replace("keep = 5", "keep = 3");
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Whether `problem` is a grasp design file.
fn is_grasp(problem: &Path) -> bool {
    std::fs::read_to_string(problem).is_ok_and(|t| t.contains("kind = \"grasp\""))
}

/// Solves `problem` into `dir/out` and returns the solution file.
fn solve(problem: &Path, dir: &Path) -> PathBuf {
    let out = dir.join("out");
    let o = effopt()
        .arg("solve")
        .arg(problem)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--no-figures"])
        // --jobs applies to grasp problems only (a contact problem refuses it).
        .args(if is_grasp(problem) {
            &["--jobs", "1"][..]
        } else {
            &[][..]
        })
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    out.join("solution.json")
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Writes `v` beside the original as `tampered.json` and verifies it: (exit code, stdout,
/// stderr).
fn verify(problem: &Path, solution: &Path, v: &Value) -> (Option<i32>, String, String) {
    let path = solution.with_file_name("tampered.json");
    std::fs::write(&path, serde_json::to_string_pretty(v).unwrap()).unwrap();
    let o = effopt()
        .arg("verify")
        .arg(problem)
        .arg(&path)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A solved grasp problem: (problem, solution file, its JSON).
fn grasp_case() -> (tempfile::TempDir, PathBuf, PathBuf, Value) {
    let dir = tempfile::tempdir().unwrap();
    let problem = small_grasp(dir.path());
    let solution = solve(&problem, dir.path());
    let v = read(&solution);
    assert!(!v["solutions"].as_array().unwrap().is_empty(), "{v}");
    (dir, problem, solution, v)
}

#[test]
fn an_untouched_grasp_solution_verifies_every_design() {
    let (_dir, problem, solution, v) = grasp_case();
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(0), "{out}");
    let designs = v["solutions"].as_array().unwrap().len();
    for n in 1..=designs {
        assert!(out.contains(&format!("gripper {n} (")), "{out}");
    }
    assert!(!out.contains("MISMATCH"), "{out}");
}

#[test]
fn a_tampered_cost_is_caught() {
    let (_dir, problem, solution, mut v) = grasp_case();
    let cost = v["solutions"][0]["cost"].as_f64().unwrap();
    v["solutions"][0]["cost"] = Value::from(cost * 0.9);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    assert!(out.contains("MISMATCH: cost"), "{out}");
}

#[test]
fn a_tampered_quality_is_caught() {
    let (_dir, problem, solution, mut v) = grasp_case();
    let q = v["solutions"][0]["grasps"][1]["quality"].as_f64().unwrap();
    v["solutions"][0]["grasps"][1]["quality"] = Value::from(q * 1.01);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    assert!(out.contains("MISMATCH: object 1: quality"), "{out}");
}

#[test]
fn a_tampered_max_violation_is_caught() {
    let (_dir, problem, solution, mut v) = grasp_case();
    v["solutions"][0]["max_violation"] = Value::from(0.25);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    assert!(out.contains("MISMATCH: max_violation"), "{out}");
}

/// The last kept design moved: every design is checked, not only the first, and a usable
/// status on a violated design is a mismatch.
#[test]
fn a_tampered_kept_design_is_caught() {
    let (_dir, problem, solution, mut v) = grasp_case();
    let last = v["solutions"].as_array().unwrap().len() - 1;
    let design = &mut v["solutions"][last];
    design["status"] = Value::from("solved");
    let opening = design["grasps"][0]["opening"].as_f64().unwrap();
    let x = design["grasps"][0]["effector"][0].as_f64().unwrap();
    design["grasps"][0]["effector"][0] = Value::from(x + 0.3 * opening);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    let section = &out[out.find(&format!("gripper {} (", last + 1)).unwrap()..];
    assert!(section.contains("VIOLATED"), "{out}");
    assert!(section.contains("MISMATCH: status solved written"), "{out}");
}

#[test]
fn a_grasp_solution_with_fewer_objects_exits_2() {
    let (_dir, problem, solution, mut v) = grasp_case();
    v["solutions"][0]["grasps"]
        .as_array_mut()
        .unwrap()
        .truncate(1);
    let (code, out, err) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(
        err.contains("does not fit the problem") && err.contains("1 grasps but the problem has 2"),
        "{err}"
    );
}

/// A contact problem: (problem, solution file, its JSON).
fn contact_case() -> (tempfile::TempDir, PathBuf, PathBuf, Value) {
    let dir = tempfile::tempdir().unwrap();
    let problem = PathBuf::from("problems/screwdriver.toml");
    let solution = solve(&problem, dir.path());
    let v = read(&solution);
    (dir, problem, solution, v)
}

#[test]
fn a_tampered_contact_objective_is_caught() {
    let (_dir, problem, solution, mut v) = contact_case();
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(0), "{out}");
    let objective = v["objective"].as_f64().unwrap();
    v["objective"] = Value::from(objective + 0.5);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    assert!(out.contains("MISMATCH: objective"), "{out}");
}

#[test]
fn a_tampered_contact_max_violation_is_caught() {
    let (_dir, problem, solution, mut v) = contact_case();
    v["max_violation"] = Value::from(0.1);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    assert!(out.contains("MISMATCH: max_violation"), "{out}");
}

#[test]
fn a_contact_solution_with_fewer_steps_exits_2() {
    let (_dir, problem, solution, mut v) = contact_case();
    v["effector"].as_array_mut().unwrap().pop();
    let (code, out, err) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(2), "{out}{err}");
    assert!(err.contains("effector has"), "{err}");
}

/// A reported surface point moved: its row is VIOLATED, and the summary's largest violation
/// says so too (the contract's `max_violation` alone does not count the consistency rows).
#[test]
fn the_contact_summary_is_coherent_with_its_rows() {
    let (_dir, problem, solution, mut v) = contact_case();
    let x = v["surfaces"][0][1][0].as_f64().unwrap();
    v["surfaces"][0][1][0] = Value::from(x + 0.01);
    let (code, out, _) = verify(&problem, &solution, &v);
    assert_eq!(code, Some(3), "{out}");
    let line = |name: &str| {
        out.lines()
            .find(|l| l.starts_with(name))
            .unwrap_or_else(|| panic!("no {name} line: {out}"))
            .to_owned()
    };
    assert!(line("surfaces vs poses").contains("VIOLATED"), "{out}");
    let largest = line("largest violation");
    assert!(largest.contains("VIOLATED"), "{out}");
    let value: f64 = largest.split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!(value >= 0.01 * 0.99, "{out}");
}
