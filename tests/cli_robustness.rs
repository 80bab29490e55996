//! `effopt` under repeated and mutated input (issue 7): the same input gives the same
//! solution.json (but for `seconds`), batches never lose a result, and mutated example problems
//! never make `effopt check` or a short `effopt solve` panic or hang.

use assert_cmd::Command;
use proptest::prelude::*;
use proptest::sample::Index;
use std::path::Path;
use std::time::Duration;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// A small contact problem with an obstacle and two cost terms that solves quickly.
const QUICK: &str = r#"kind = "contact"
[effector]
dofs = ["x", "y", "theta"]
max_speed = 1.0
max_turn_rate = 0.5
[[steps]]
object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { point = [0.0, 0.5], tangent = [0.0, 1.0] } ]
[[steps]]
pose = [0.0, 0.1, 0.0]
h = 0.5
contacts = [ { point = [0.0, 0.6], tangent = [0.0, 1.0] } ]
[[obstacles]]
polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]
[[cost]]
term = "proximity"
[[cost]]
term = "path_length"
weight = 0.1
"#;

/// Solves `problem` into `out` and returns solution.json without its timing field.
fn solve_without_seconds(problem: &Path, out: &Path) -> serde_json::Value {
    effopt()
        .arg("solve")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("solution.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let seconds = v.as_object_mut().unwrap().remove("seconds");
    assert!(seconds.is_some_and(|s| s.as_f64().is_some()), "{text}");
    v
}

#[test]
fn rerunning_the_same_input_gives_the_same_solution() {
    let dir = tempfile::tempdir().unwrap();
    let quick = dir.path().join("quick.toml");
    std::fs::write(&quick, QUICK).unwrap();
    for problem in [quick.as_path(), Path::new("problems/cam.toml")] {
        let a = solve_without_seconds(problem, &dir.path().join("a"));
        let b = solve_without_seconds(problem, &dir.path().join("b"));
        assert_eq!(a, b, "{}", problem.display());
        // Solving again into the same folder replaces the result with the same one.
        let c = solve_without_seconds(problem, &dir.path().join("a"));
        assert_eq!(a, c, "{}", problem.display());
    }
}

#[test]
fn a_batch_solves_each_problem_as_alone() {
    let dir = tempfile::tempdir().unwrap();
    let quick = dir.path().join("quick.toml");
    std::fs::write(&quick, QUICK).unwrap();
    let alone = solve_without_seconds(&quick, &dir.path().join("alone"));
    let out = dir.path().join("batch");
    effopt()
        .args(["solve", "--quiet", "problems/cam.toml"])
        .arg(&quick)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let text = std::fs::read_to_string(out.join("quick").join("solution.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    assert_eq!(v, alone);
    assert!(out.join("cam").join("solution.json").exists());
}

#[test]
fn a_batch_never_overwrites_one_result_with_another() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("a")).unwrap();
    std::fs::create_dir_all(dir.path().join("b")).unwrap();
    std::fs::write(dir.path().join("a/p.toml"), QUICK).unwrap();
    let other = QUICK.replace("weight = 0.1", "weight = 0.2");
    std::fs::write(dir.path().join("b/p.toml"), other).unwrap();
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(dir.path().join("a/p.toml"))
        .arg(dir.path().join("b/p.toml"))
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    // Either the batch is refused up front (exit 2, nothing written) or both results are kept.
    if o.status.code() == Some(2) {
        assert!(!out.exists());
        return;
    }
    let mut solutions = 0;
    for e in walk(&out) {
        if e.file_name().is_some_and(|n| n == "solution.json") {
            solutions += 1;
        }
    }
    assert_eq!(solutions, 2, "one result was overwritten");
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out
}

// ---- mutated example problems ------------------------------------------------------------------

/// Example problems that load and (for contact) solve quickly.
const EXAMPLES: &[&str] = &[
    "problems/cam.toml",
    "problems/square-slide.toml",
    "problems/jar-1.toml",
    "problems/pickup-1.toml",
    "problems/screwdriver.toml",
    "problems/grasp-compact.toml",
    "problems/grasp-nonconvex.toml",
    "problems/quality-square.toml",
    "problems/quality-polygons.toml",
];

/// The first this many of [`EXAMPLES`] are contact problems (which `solve` solves).
const CONTACT_EXAMPLES: usize = 5;

/// Replacements for a number.
const NUMBERS: &[&str] = &["0", "-1", "1e308", "nan", "-0.0", "1e-300", "inf", "2"];

/// One mutation of a problem text.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(Index),
    DuplicateLine(Index),
    SwapLines(Index, Index),
    ReplaceNumber(Index, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<Index>().prop_map(Mutation::DeleteLine),
        any::<Index>().prop_map(Mutation::DuplicateLine),
        (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (any::<Index>(), 0..NUMBERS.len()).prop_map(|(i, n)| Mutation::ReplaceNumber(i, n)),
    ]
}

/// Byte ranges of the numbers in `text` (outside comments).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let code = line.split('#').next().unwrap();
        let b = code.as_bytes();
        let mut i = 0;
        while i < b.len() {
            let starts = b[i].is_ascii_digit()
                || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit());
            let inside_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
            if starts && !inside_word {
                let j = i
                    + 1
                    + code[i + 1..]
                        .find(|c: char| !(c.is_ascii_digit() || ".eE-+".contains(c)))
                        .unwrap_or(code.len() - i - 1);
                out.push((offset + i, offset + j));
                i = j;
            } else {
                i += 1;
            }
        }
        offset += line.len();
    }
    out
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    match m {
        Mutation::DeleteLine(i) => {
            lines.remove(i.index(lines.len()));
        }
        Mutation::DuplicateLine(i) => {
            let k = i.index(lines.len());
            lines.insert(k, lines[k]);
        }
        Mutation::SwapLines(a, b) => {
            let (a, b) = (a.index(lines.len()), b.index(lines.len()));
            lines.swap(a, b);
        }
        Mutation::ReplaceNumber(i, n) => {
            let nums = numbers(text);
            let (s, e) = nums[i.index(nums.len())];
            return format!("{}{}{}", &text[..s], NUMBERS[*n], &text[e..]);
        }
    }
    lines.join("\n") + "\n"
}

/// Runs effopt with a hard timeout and checks: no panic, an exit status in `allowed`.
fn run_bounded(args: &[&std::ffi::OsStr], allowed: &[i32], timeout: Duration) -> String {
    let o = effopt().args(args).timeout(timeout).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    let code = o.status.code();
    assert!(
        code.is_some_and(|c| allowed.contains(&c)),
        "{args:?}: exit {code:?} (a hang or a crash?): {stderr}"
    );
    stderr
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn check_never_panics_on_mutated_examples(
        file in 0..EXAMPLES.len(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = std::fs::read_to_string(EXAMPLES[file]).unwrap();
        for m in &ms {
            text = apply(&text, m);
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        std::fs::write(&path, &text).unwrap();
        let stderr = run_bounded(
            &["check".as_ref(), path.as_os_str()],
            &[0, 2],
            Duration::from_secs(30),
        );
        // Every refusal names the file.
        if !stderr.is_empty() {
            prop_assert!(stderr.contains("m.toml"), "{}", stderr);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn a_short_solve_never_panics_on_mutated_examples(
        file in 0..CONTACT_EXAMPLES,
        ms in prop::collection::vec(mutation(), 0..2),
    ) {
        let mut text = std::fs::read_to_string(EXAMPLES[file]).unwrap();
        for m in &ms {
            text = apply(&text, m);
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.toml");
        std::fs::write(&path, &text).unwrap();
        let out = dir.path().join("out");
        let stderr = run_bounded(
            &[
                "solve".as_ref(),
                path.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
                "--quiet".as_ref(),
                "--time-limit".as_ref(),
                "1".as_ref(),
            ],
            &[0, 2, 3],
            Duration::from_secs(60),
        );
        let solution = out.join("solution.json");
        if solution.exists() {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&solution).unwrap()).unwrap();
            prop_assert!(v["status"].is_string(), "{}", v);
            eprintln!("solved a mutated {}: {}", EXAMPLES[file], v["status"]);
            // A usable word only for a point that the independent check accepts.
            if v["status"] == "solved" || v["status"] == "feasible" {
                let o = effopt().arg("verify").arg(&path).arg(&solution).output().unwrap();
                prop_assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stdout));
            }
        } else {
            prop_assert!(!stderr.is_empty());
        }
    }
}

#[test]
fn solved_examples_pass_verify() {
    // `solved` is never written for a point whose violation is above the tolerance: the
    // independent recomputation of `effopt verify` agrees.
    let dir = tempfile::tempdir().unwrap();
    let quick = dir.path().join("quick.toml");
    std::fs::write(&quick, QUICK).unwrap();
    for problem in [quick.as_path(), Path::new("problems/cam.toml")] {
        let out = dir.path().join(problem.file_stem().unwrap());
        let v = solve_without_seconds(problem, &out);
        assert!(v["status"] == "solved" || v["status"] == "feasible", "{v}");
        effopt()
            .arg("verify")
            .arg(problem)
            .arg(out.join("solution.json"))
            .assert()
            .success();
    }
}

#[test]
fn an_output_folder_that_is_a_file_is_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::write(&out, "not a folder").unwrap();
    let o = effopt()
        .args(["solve", "problems/cam.toml", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("out") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "not a folder");
}

#[test]
fn usage_errors_are_exit_2() {
    for args in [
        &["solve", "problems/cam.toml"][..],
        &[
            "solve",
            "problems/cam.toml",
            "--out",
            "x",
            "--time-limit",
            "0",
        ],
        &[
            "solve",
            "problems/cam.toml",
            "--out",
            "x",
            "--time-limit",
            "nan",
        ],
        &[
            "solve",
            "problems/cam.toml",
            "--out",
            "x",
            "--time-limit",
            "soon",
        ],
        &["solve", "--out", "x"],
        &["frobnicate"],
    ] {
        let o = effopt()
            .args(args)
            .current_dir(std::env::temp_dir())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn number_mutation_finds_the_numbers() {
    let t = "a = [1.0, -2e-3] # 7\nb_2 = 3\n";
    let n: Vec<&str> = numbers(t).iter().map(|&(s, e)| &t[s..e]).collect();
    assert_eq!(n, ["1.0", "-2e-3", "3"]);
}
