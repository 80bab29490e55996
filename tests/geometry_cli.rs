//! The exact union SDF on degenerate layouts, seen through `effopt verify` and `effopt solve`:
//! an object sliding along its own bottom edge, (a) with the effector rigidly following it (every
//! snapshot the same in the effector's frame, up to rounding: the default initial guess of a
//! 3-DOF problem) and (b) with the effector standing still under a contact point fixed in the
//! world (the snapshots in E share their bottom edge line, the contact point on it). The known
//! solutions have non-penetration violation 0: every contact point lies on the boundary of the
//! other snapshots' union.

use assert_cmd::Command;
use std::fmt::Write;
use std::path::Path;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// The object's turn (its bottom edge, the slide direction, turned by it), where not 0.
const THETA: f64 = 0.3;
const STEPS: usize = 8;
const STEP: f64 = 0.1;

fn object_pose(theta: f64, k: usize) -> [f64; 3] {
    let d = STEP * k as f64;
    [d * theta.cos(), d * theta.sin(), theta]
}

/// A 1 x 0.5 rectangle sliding by `STEP` per step along its bottom edge; contacts at object
/// points `contact(k)` with tangent `[1, 0]`.
fn problem(
    theta: f64,
    dofs: &str,
    start: [f64; 3],
    contacts: impl Fn(usize) -> Vec<[f64; 2]>,
) -> String {
    let mut s = String::from("kind = \"contact\"\nname = \"bottom-edge slide\"\n\n[effector]\n");
    writeln!(s, "dofs = {dofs}\nstart = {start:?}\nfix_start = true\n").unwrap();
    for k in 0..=STEPS {
        s.push_str("[[steps]]\n");
        if k == 0 {
            s.push_str("object = [[-0.5, -0.25], [0.5, -0.25], [0.5, 0.25], [-0.5, 0.25]]\n");
        }
        writeln!(s, "pose = {:?}", object_pose(theta, k)).unwrap();
        let list: Vec<String> = contacts(k)
            .iter()
            .map(|p| format!("{{ point = {p:?}, tangent = [1.0, 0.0] }}"))
            .collect();
        writeln!(s, "contacts = [{}]\n", list.join(", ")).unwrap();
    }
    s.push_str("[[cost]]\nterm = \"constant\"\n");
    s
}

/// A solution file: `effector` poses, zero path lengths, the contact points in E.
fn solution(effector: &[[f64; 3]], surfaces: &[Vec<[f64; 2]>]) -> String {
    serde_json::json!({
        "kind": "contact",
        "status": "solved",
        "objective": 1.0,
        "iterations": 0,
        "seconds": 0.0,
        "max_violation": 0.0,
        "effector": effector,
        "path_length": vec![vec![0.0; STEPS]; surfaces.len()],
        "surfaces": surfaces,
    })
    .to_string()
}

/// Runs `effopt verify` and returns its `max_violation`.
fn verify(problem: &Path, solution: &Path) -> f64 {
    let out = effopt()
        .arg("verify")
        .arg(problem)
        .arg(solution)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("max_violation"))
        .unwrap_or_else(|| panic!("{stdout}"));
    line.split_whitespace().nth(1).unwrap().parse().unwrap()
}

#[test]
fn verify_the_effector_following_a_sliding_object() {
    let dir = tempfile::tempdir().unwrap();
    let contacts = |_k: usize| vec![[-0.3, -0.25], [0.2, -0.25]];
    let path = dir.path().join("follow.toml");
    let start = object_pose(THETA, 0);
    std::fs::write(
        &path,
        problem(THETA, "[\"x\", \"y\", \"theta\"]", start, contacts),
    )
    .unwrap();
    // The effector frame is the object's frame at every step: the contact points in E are the
    // object points.
    let effector: Vec<[f64; 3]> = (0..=STEPS).map(|k| object_pose(THETA, k)).collect();
    let surfaces: Vec<Vec<[f64; 2]>> = (0..2)
        .map(|i| (0..=STEPS).map(|k| contacts(k)[i]).collect())
        .collect();
    let sol = dir.path().join("follow.json");
    std::fs::write(&sol, solution(&effector, &surfaces)).unwrap();
    let v = verify(&path, &sol);
    assert!(v <= 1e-12, "max_violation {v}");
}

#[test]
fn verify_a_still_effector_under_a_sliding_object() {
    let dir = tempfile::tempdir().unwrap();
    // Three contacts stay at world points: in the object's frame they move back along the
    // bottom and top edges as the object slides forward.
    let at_k0 = [[0.45, -0.25], [0.3, -0.25], [0.35, 0.25]];
    let contacts = |k: usize| {
        at_k0
            .iter()
            .map(|p| [p[0] - STEP * k as f64, p[1]])
            .collect::<Vec<_>>()
    };
    for theta in [0.0, THETA] {
        let path = dir.path().join("still.toml");
        std::fs::write(&path, problem(theta, "[\"x\"]", [0.0; 3], contacts)).unwrap();
        let effector = vec![[0.0, 0.0, 0.0]; STEPS + 1];
        let (s, c) = theta.sin_cos();
        let surfaces: Vec<Vec<[f64; 2]>> = at_k0
            .iter()
            .map(|p| vec![[c * p[0] - s * p[1], s * p[0] + c * p[1]]; STEPS + 1])
            .collect();
        let sol = dir.path().join("still.json");
        std::fs::write(&sol, solution(&effector, &surfaces)).unwrap();
        let v = verify(&path, &sol);
        assert!(v <= 1e-12, "turn {theta}: max_violation {v}");
    }
}

#[test]
fn solve_from_the_effector_following_a_sliding_object() {
    // With a constant cost the default initial guess (the effector following the object) is
    // optimal: the solve must end `solved` at a point that verifies.
    let dir = tempfile::tempdir().unwrap();
    let contacts = |_k: usize| vec![[-0.3, -0.25], [0.2, -0.25]];
    let path = dir.path().join("follow.toml");
    let start = object_pose(THETA, 0);
    std::fs::write(
        &path,
        problem(THETA, "[\"x\", \"y\", \"theta\"]", start, contacts),
    )
    .unwrap();
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    let text = std::fs::read_to_string(out.join("solution.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(o.status.code(), Some(0), "{v}");
    assert_eq!(v["status"], "solved", "{v}");
    assert!(v["max_violation"].as_f64().unwrap() <= 1e-8, "{v}");
    assert!(verify(&path, &out.join("solution.json")) <= 1e-8);
}
