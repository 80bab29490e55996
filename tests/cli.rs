//! The `effopt` binary end to end: help, version, validation and grasp quality.

use assert_cmd::Command;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

#[test]
fn help_and_version() {
    let out = effopt()
        .arg("--help")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let help = String::from_utf8(out).unwrap();
    assert!(
        help.contains("grasp-quality") && help.contains("check"),
        "{help}"
    );
    let out = effopt()
        .arg("--version")
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    // The crate's version, then the Ipopt version linked.
    let version = String::from_utf8(out).unwrap();
    assert!(
        version.starts_with(&format!("effopt {} (Ipopt 3.", env!("CARGO_PKG_VERSION"))),
        "{version}"
    );
}

#[test]
fn check_accepts_every_example_problem() {
    let mut files: Vec<_> = std::fs::read_dir("problems")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 10, "{files:?}");
    effopt().arg("check").args(&files).assert().success();
}

#[test]
fn check_rejects_invalid_input_with_status_2_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "kind = \"grasp-quality\"\n[[objects]]\npolygon = [[0, 0], [1, 0], [1, 1]]\n\
         contacts = [ { edge = 0, t = 1.5, jaw = 0 }, { edge = 1, t = 0.5, jaw = 1 } ]\n",
    )
    .unwrap();
    let out = effopt()
        .arg("check")
        .arg(&path)
        .assert()
        .code(2)
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8(out).unwrap();
    assert!(
        err.contains("bad.toml:4:") && err.contains("objects[0].contacts[0].t"),
        "{err}"
    );
}

#[test]
fn grasp_quality_of_the_contract_square_is_two() {
    let out = effopt()
        .args(["grasp-quality", "problems/quality-square.toml"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    let q = v["objects"][0]["quality"].as_f64().unwrap();
    assert!((q - 2.0).abs() < 1e-6, "{v}");
    assert_eq!(
        v["objects"][0]["normal_forces"].as_array().unwrap().len(),
        2
    );
}

#[test]
fn grasp_quality_refuses_other_kinds() {
    effopt()
        .args(["grasp-quality", "problems/cam.toml"])
        .assert()
        .code(2);
}

#[test]
fn no_progress_output_when_stderr_is_not_a_terminal() {
    // assert_cmd pipes stderr, so it is not a terminal: only the final summary may appear, not
    // the progress line (iteration figures) nor a progress bar.
    let dir = tempfile::tempdir().unwrap();
    let out = effopt()
        .args(["solve", "problems/jar-1.toml", "--no-figures", "--out"])
        .arg(dir.path())
        .assert()
        .success()
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8(out).unwrap();
    // The summary line names the status (jar-1 converges: `solved`).
    assert!(
        err.contains("jar opener 1: solved |") && err.contains("wrote"),
        "{err}"
    );
    assert!(
        !err.contains("inf_pr") && !err.contains('\r') && !err.contains("\u{1b}["),
        "{err}"
    );
    let quiet = effopt()
        .args([
            "solve",
            "problems/jar-1.toml",
            "--no-figures",
            "--quiet",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .success()
        .get_output()
        .stderr
        .clone();
    assert!(quiet.is_empty(), "{}", String::from_utf8_lossy(&quiet));
}

#[test]
fn export_does_not_replace_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    effopt()
        .args(["solve", "problems/jar-1.toml", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let figure = std::fs::read(dir.path().join("effector.svg")).unwrap();
    let o = effopt()
        .arg("export")
        .arg(dir.path().join("solution.json"))
        .args(["--format", "svg"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{o:?}");
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("non-penetration ok"),
        "{o:?}"
    );
    assert!(dir.path().join("profile.svg").exists());
    assert_eq!(
        std::fs::read(dir.path().join("effector.svg")).unwrap(),
        figure
    );
}
