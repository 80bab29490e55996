//! `effopt solve FILE --out DIR` on bad input (issue 7): exit status 2, a message naming the
//! file, the field path and the line:column of the offending value, and nothing written.
//!
//! Each case edits one valid base text (checked valid by `base_texts_are_valid`) so that the
//! edit is the only reason for the refusal.
//!
//! One test binary, organised by what a case checks: this file holds the valid base texts
//! (`CONTACT`, `GRASP`, `QUALITY`, `CONTACT_JSON`) and the helpers every module shares (`edit`,
//! `loc`, `solve_refused`, `refused`, `refused_syntax`); `syntax` covers malformed TOML/JSON,
//! the `kind` field and unknown names and fields with their did-you-mean hints; `structure`
//! the steps, contacts and objects a problem must have and the semantic checks of thesis
//! Sec. 2.1.1; `values` single values (NaN/infinity, wrong types, zero or negative `h`, rates,
//! weights, DOFs, indices and ranges); `polygon` polygon validity; `limits` the size limits;
//! `files` unreadable or unsupported files and batches of several files.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

mod files;
mod limits;
mod polygon;
mod structure;
mod syntax;
mod values;

/// A valid contact problem: a 3 x 3 square, N_t = 3, N_c = 2 (contact 0 slides left along the
/// bottom edge, contact 1 up the left edge), one obstacle, one cost term.
const CONTACT: &str = r#"kind = "contact"
name = "base"

[effector]
dofs = ["x", "y", "theta"]
start = [0.0, 0.0, 0.0]
max_speed = 1.0
max_turn_rate = 0.5

[[steps]]
object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { point = [3.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 0.0], tangent = [0.0, 1.0] } ]

[[steps]]
pose = [0.0, 0.1, 0.0]
h = 0.5
contacts = [ { point = [2.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 1.0], tangent = [0.0, 1.0] } ]

[[steps]]
pose = [0.0, 0.2, 0.0]
contacts = [ { point = [1.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 2.0], tangent = [0.0, 1.0] } ]

[[steps]]
pose = [0.0, 0.3, 0.0]
contacts = [ { point = [0.5, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 3.0], tangent = [0.0, 1.0] } ]

[[obstacles]]
polygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]

[[cost]]
term = "proximity"
weight = 1.0

[solver]
parameterization = "auto"
max_iterations = 100
tolerance = 1e-6
"#;

/// A valid grasp design problem.
const GRASP: &str = r#"kind = "grasp"
friction = 0.3
preload = 1.0
cost = "compact"
cost_weight = 1.0
restarts = 4
keep = 2
seed = 1

[[objects]]
polygon = [[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { edge = 0, jaw = 0, t = 0.5 }, { edge = 2, jaw = 1 } ]
"#;

/// A valid grasp-quality evaluation.
const QUALITY: &str = r#"kind = "grasp-quality"
friction = 0.3
preload = 1.0

[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
contacts = [ { edge = 3, t = 0.5, jaw = 0 }, { edge = 1, t = 0.5, jaw = 1 } ]
"#;

/// The contact problem in JSON.
const CONTACT_JSON: &str = r#"{
  "kind": "contact",
  "effector": {"dofs": ["x", "theta"]},
  "steps": [
    {"object": [[0, 0], [1, 0], [1, 1], [0, 1]], "pose": [0, 0, 0],
     "contacts": [{"point": [0, 0.5], "tangent": [0, 1]}]},
    {"pose": [0, 0.1, 0], "h": 0.5,
     "contacts": [{"point": [0, 0.6], "tangent": [0, 1]}]}
  ]
}
"#;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// `text` with `from` (which must occur exactly once) replaced by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} is not unique");
    text.replacen(from, to, 1)
}

/// `line:column` (1-based, characters) of `needle` in `text`; the needle must occur exactly
/// once (without its `|`), and a `|` in it marks the position meant (default: its start).
fn loc(text: &str, needle: &str) -> String {
    let mark = needle.find('|').unwrap_or(0);
    let plain = needle.replacen('|', "", 1);
    assert_eq!(text.matches(&plain).count(), 1, "{plain:?} is not unique");
    let at = text.find(&plain).unwrap() + mark;
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    format!("{line}:{col}")
}

/// Every file below `dir`, relative, sorted.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Runs `effopt solve` on the files (name, text) written to a fresh folder with `--out
/// DIR/out`; asserts exit status 2, empty stdout, and that the folder holds exactly the
/// inputs afterwards (no output folder, no temporary file). Returns stderr and the folder.
fn solve_refused(files: &[(&str, &str)]) -> (String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = effopt();
    cmd.arg("solve");
    for (name, text) in files {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        cmd.arg(&path);
    }
    let out = dir.path().join("out");
    let output = cmd.arg("--out").arg(&out).output().unwrap();
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(output.stdout.is_empty(), "{:?}", output.stdout);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let mut inputs: Vec<PathBuf> = files.iter().map(|(n, _)| PathBuf::from(n)).collect();
    inputs.sort();
    assert_eq!(
        files_under(dir.path()),
        inputs,
        "something was written: {stderr}"
    );
    (stderr, dir)
}

/// Asserts `effopt solve` refuses `text` (written as `name`) with a message
/// `FILE:LINE:COLUMN: FIELD: ...` containing `words`; `at` locates the value (see [`loc`]).
fn refused(name: &str, text: &str, field: &str, at: &str, words: &str) -> String {
    let (stderr, dir) = solve_refused(&[(name, text)]);
    let file = dir.path().join(name);
    let head = format!("{}:{}: {field}: ", file.display(), loc(text, at));
    assert!(stderr.contains(&head), "{stderr:?} lacks {head:?}");
    assert!(stderr.contains(words), "{stderr:?} lacks {words:?}");
    stderr
}

/// A syntax error: `FILE:LINE:COLUMN: syntax error`.
fn refused_syntax(name: &str, text: &str, at: &str) -> String {
    let (stderr, dir) = solve_refused(&[(name, text)]);
    let head = format!(
        "{}:{}: syntax error",
        dir.path().join(name).display(),
        loc(text, at)
    );
    assert!(stderr.contains(&head), "{stderr:?} lacks {head:?}");
    stderr
}

fn contact(from: &str, to: &str) -> String {
    edit(CONTACT, from, to)
}

fn grasp(from: &str, to: &str) -> String {
    edit(GRASP, from, to)
}

#[test]
fn base_texts_are_valid() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("c.toml", CONTACT),
        ("g.toml", GRASP),
        ("q.toml", QUALITY),
        ("c.json", CONTACT_JSON),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
        effopt()
            .arg("check")
            .arg(dir.path().join(name))
            .assert()
            .success();
    }
}
