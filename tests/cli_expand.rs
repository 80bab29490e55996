//! `effopt expand`: the canonical form on stdout, equal to the file it came from when read back,
//! and solving the expansion gives the same solution as solving the shorthand. Also
//! `effopt check --json`, which reports the expanded problem's counts.

use assert_cmd::Command;
use effopt::io::load_problem;
use std::path::Path;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

fn expand(file: &str, format: &str) -> String {
    let out = effopt()
        .args(["expand", file, "--format", format])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    String::from_utf8(out).unwrap()
}

#[test]
fn expand_prints_a_canonical_file_equal_to_the_shorthand() {
    let dir = tempfile::tempdir().unwrap();
    for file in [
        "problems/cam.toml",
        "problems/box-tipping.toml",
        "problems/grasp-torque.toml",
    ] {
        let original = load_problem(file).unwrap();
        for (format, ext) in [("toml", "toml"), ("json", "json")] {
            let text = expand(file, format);
            if file.contains("/cam") || file.contains("/box") {
                assert!(text.contains("steps") && !text.contains("motion"), "{text}");
            }
            let path = dir.path().join(format!("expanded.{ext}"));
            std::fs::write(&path, &text).unwrap();
            assert_eq!(load_problem(&path).unwrap(), original, "{file} as {format}");
        }
    }
    // TOML is the default.
    let out = effopt()
        .args(["expand", "problems/cam.toml"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    assert_eq!(
        String::from_utf8(out).unwrap(),
        expand("problems/cam.toml", "toml")
    );
}

#[test]
fn expand_refuses_an_invalid_file_with_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    let text = std::fs::read_to_string("problems/cam.toml")
        .unwrap()
        .replace("edge = 3", "edge = 7");
    std::fs::write(&path, text).unwrap();
    let out = effopt()
        .arg("expand")
        .arg(&path)
        .assert()
        .code(2)
        .get_output()
        .clone();
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains(": contacts[0].edge: edge index 7"), "{err}");
}

fn solve(problem: &Path, out: &Path) -> serde_json::Value {
    effopt()
        .arg("solve")
        .arg(problem)
        .args(["--no-figures", "--quiet", "--out"])
        .arg(out)
        .assert()
        .success();
    serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap()
}

#[test]
fn solving_the_expansion_gives_the_shorthands_solution() {
    let dir = tempfile::tempdir().unwrap();
    // The square slide with N_t = 6: a solve of some 60 iterations.
    let text = std::fs::read_to_string("problems/square-slide.toml")
        .unwrap()
        .replace("steps = 20", "steps = 6")
        .replace("step = 20", "step = 6");
    let short = dir.path().join("short.toml");
    std::fs::write(&short, text).unwrap();
    let expanded = dir.path().join("expanded.toml");
    std::fs::write(&expanded, expand(short.to_str().unwrap(), "toml")).unwrap();
    assert_eq!(
        load_problem(&short).unwrap(),
        load_problem(&expanded).unwrap()
    );
    let a = solve(&short, &dir.path().join("a"));
    let b = solve(&expanded, &dir.path().join("b"));
    assert_eq!(a["status"], "solved", "{a}");
    assert!(a["iterations"].as_u64().unwrap() > 0, "{a}");
    for key in [
        "status",
        "objective",
        "iterations",
        "max_violation",
        "effector",
        "path_length",
        "surfaces",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
}

#[test]
fn check_json_prints_one_object_per_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    let text = std::fs::read_to_string("problems/cam.toml")
        .unwrap()
        .replace("steps = 10", "steps = 0");
    std::fs::write(&bad, &text).unwrap();
    let out = effopt()
        .args([
            "check",
            "--json",
            "problems/cam.toml",
            "problems/square-slide.toml",
            "problems/grasp-torque.toml",
        ])
        .arg(&bad)
        .assert()
        .code(2)
        .get_output()
        .stdout
        .clone();
    let lines: Vec<serde_json::Value> = String::from_utf8(out)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    let cam = &lines[0];
    assert_eq!(cam["valid"], true);
    assert_eq!(cam["kind"], "contact");
    assert_eq!(
        (cam["intervals"].as_u64(), cam["steps"].as_u64()),
        (Some(10), Some(11))
    );
    assert_eq!(
        (cam["contacts"].as_u64(), cam["dofs"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(cam["fully_determined"], true);
    assert_eq!(cam["over_determined"], false);
    assert_eq!(lines[1]["fully_determined"], false);
    assert_eq!(lines[2]["kind"], "grasp");
    assert_eq!(lines[2]["objects"], 4);
    let e = &lines[3];
    assert_eq!(e["valid"], false);
    assert_eq!(e["field"], "motion.steps");
    let line = text
        .lines()
        .position(|l| l.starts_with("steps = 0"))
        .unwrap()
        + 1;
    assert_eq!(
        (e["line"].as_u64(), e["column"].as_u64()),
        (Some(line as u64), Some(9))
    );
    assert!(
        e["error"]
            .as_str()
            .unwrap()
            .contains("N_t = 0 is out of range"),
        "{e}"
    );
}
