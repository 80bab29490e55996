//! `effopt grasp-quality` on objects whose grasp QP has no solution: stdout keeps the
//! contract's JSON (`quality: null`), and stderr names each such object and why (no stable
//! grasp at its orientation; the nearest sampled orientation with one, or that none has).

use std::process::Command;

fn grasp_quality(text: &str) -> (serde_json::Value, String, Option<i32>) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("q.toml");
    std::fs::write(&path, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_effopt"))
        .arg("grasp-quality")
        .arg(&path)
        .output()
        .unwrap();
    let err = String::from_utf8(o.stderr).unwrap();
    let out = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| panic!("{e}: {err}"));
    (out, err, o.status.code())
}

#[test]
fn a_null_quality_says_which_object_and_why() {
    // Object 0: both jaws on the bottom face, no external force: the contact forces cannot
    // balance at any orientation. Object 1: jaws on facing sides, a stable grasp.
    let (out, err, code) = grasp_quality(
        r#"
kind = "grasp-quality"
friction = 0.3

[[objects]]
polygon = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
contacts = [ { edge = 0, t = 0.3, jaw = 0 }, { edge = 0, t = 0.7, jaw = 1 } ]

[[objects]]
polygon = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]
contacts = [ { edge = 3, t = 0.5, jaw = 0 }, { edge = 1, t = 0.5, jaw = 1 } ]
"#,
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(out["objects"][0]["quality"].is_null(), "{out}");
    assert!(
        out["objects"][1]["quality"].as_f64().unwrap() > 0.0,
        "{out}"
    );
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("quality null")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].contains("object 0 (theta = 0)"), "{err}");
    assert!(lines[0].contains("no stable grasp"), "{err}");
    assert!(
        lines[0].contains("none of 720 sampled orientations"),
        "{err}"
    );
}

#[test]
fn a_null_quality_names_the_nearest_orientation_that_has_one() {
    // A triangle pinched at its base and two upper edges under a side load: the QP has no
    // solution at theta = 0; the orientation the note names has one.
    let file = |theta: f64| {
        format!(
            r#"
kind = "grasp-quality"
friction = 0.5
wrench = [0.1, 0.0, 0.0]

[[objects]]
polygon = [[0.0, 0.0], [2.0, 0.0], [1.0, 1.5]]
theta = {theta:?}
contacts = [ {{ edge = 0, t = 0.5, jaw = 0 }}, {{ edge = 1, t = 0.6, jaw = 1 }}, {{ edge = 2, t = 0.4, jaw = 1 }} ]
"#
        )
    };
    let (out, err, code) = grasp_quality(&file(0.0));
    assert_eq!(code, Some(0), "{err}");
    assert!(out["objects"][0]["quality"].is_null(), "{out}");
    assert!(err.contains("object 0 (theta = 0)"), "{err}");
    let at = err
        .split("has a solution at theta = ")
        .nth(1)
        .unwrap_or_else(|| panic!("{err}"));
    let theta: f64 = at.split(' ').next().unwrap().parse().unwrap();
    assert!(theta != 0.0 && theta.abs() < std::f64::consts::PI, "{err}");
    let (out, err, _) = grasp_quality(&file(theta));
    assert!(
        out["objects"][0]["quality"].as_f64().is_some(),
        "{out} {err}"
    );
    assert!(!err.contains("quality null"), "{err}");
}
