//! What the new-user trial tests share: the binary, and the problem files they write.

#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

pub fn effopt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_effopt"))
}

pub fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("effopt runs")
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A unit square whose contacts the program chooses, `restarts` runs.
pub fn auto_square(dir: &Path, restarts: usize) -> std::path::PathBuf {
    let path = dir.join(format!("square-{restarts}.toml"));
    std::fs::write(
        &path,
        format!(
            "kind = \"grasp\"\nrestarts = {restarts}\n[[objects]]\npolygon = {{ rectangle = [1.0, 1.0] }}\ncontacts = \"auto\"\n"
        ),
    )
    .unwrap();
    path
}

/// The triangle of `name`, turned a quarter turn about its centroid and held at the middles
/// of its two upper sides; `apex` is its top vertex.
pub fn triangle(dir: &Path, name: &str, apex: f64) -> std::path::PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            r#"kind = "contact"
name = "{name}"
[effector]
dofs = ["x", "y", "theta"]
max_speed = 0.2
max_turn_rate = 0.2
[object]
polygon = [[0.0, 0.0], [2.0, 0.0], [1.0, {apex}]]
[motion]
steps = 8
rotate = {{ pivot = [1.0, 0.5], angle = 1.0 }}
[[contacts]]
edge = 1
t = 0.5
[[contacts]]
edge = 2
t = 0.5
[[cost]]
term = "path_length"
"#
        ),
    )
    .unwrap();
    path
}

pub fn solve_quiet(problem: &Path, out: &Path, extra: &[&str]) -> Output {
    run(effopt()
        .arg("solve")
        .arg(problem)
        .args(["--no-figures", "--quiet", "--out"])
        .arg(out)
        .args(extra))
}
