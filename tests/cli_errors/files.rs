//! Whole files refused before their content is checked: a missing file, an extension
//! other than `.toml`/`.json`, bytes that are not UTF-8, and a grasp-quality file (which is
//! evaluated, not solved); then batches, where one invalid file means nothing is written for any
//! file, every invalid file is reported, and an existing output folder is left untouched.

use crate::{contact, effopt, files_under, grasp, solve_refused, CONTACT, QUALITY};
use std::path::PathBuf;

// ---- files -----------------------------------------------------------------------------------

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(dir.path().join("nope.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("nope.toml") && stderr.contains("cannot read"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn unknown_extension() {
    let stderr = solve_refused(&[("p.txt", CONTACT)]).0;
    assert!(
        stderr.contains("p.txt") && stderr.contains("*.toml or *.json"),
        "{stderr}"
    );
}

#[test]
fn not_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(&path, b"kind = \"contact\"\nname = \"\xff\"\n").unwrap();
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("p.toml") && stderr.contains("not UTF-8"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_grasp_quality_file_is_not_solved() {
    let stderr = solve_refused(&[("q.toml", QUALITY)]).0;
    assert!(
        stderr.contains("q.toml") && stderr.contains("grasp-quality"),
        "{stderr}"
    );
}

// ---- batches ---------------------------------------------------------------------------------

#[test]
fn a_batch_whose_second_file_is_invalid_writes_nothing() {
    let bad = contact("h = 0.5", "h = -0.5");
    let stderr = solve_refused(&[("a.toml", CONTACT), ("b.toml", &bad)]).0;
    assert!(
        stderr.contains("b.toml:") && stderr.contains(": steps[1].h: "),
        "{stderr}"
    );
    assert!(!stderr.contains("a.toml"), "{stderr}");
}

#[test]
fn a_batch_with_an_invalid_grasp_file_writes_nothing() {
    let bad = grasp("t = 0.5", "t = 2.0");
    let stderr = solve_refused(&[("a.toml", CONTACT), ("g.toml", &bad)]).0;
    assert!(stderr.contains(": objects[0].contacts[0].t: "), "{stderr}");
}

#[test]
fn every_invalid_file_of_a_batch_is_reported() {
    let bad1 = contact("h = 0.5", "h = 0.0");
    let bad2 = grasp("seed = 1", "sed = 1");
    let stderr = solve_refused(&[("a.toml", &bad1), ("b.toml", CONTACT), ("c.toml", &bad2)]).0;
    assert!(
        stderr.contains("a.toml:") && stderr.contains("c.toml:"),
        "{stderr}"
    );
}

#[test]
fn an_invalid_file_leaves_an_existing_output_folder_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("solution.json"), "{\"status\": \"solved\"}\n").unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(&path, contact("h = 0.5", "h = nan")).unwrap();
    effopt()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    assert_eq!(files_under(&out), vec![PathBuf::from("solution.json")]);
    assert_eq!(
        std::fs::read_to_string(out.join("solution.json")).unwrap(),
        "{\"status\": \"solved\"}\n"
    );
}
