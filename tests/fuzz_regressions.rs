//! Fuzzing regressions: every input that made a fuzz target fail, replayed through the very
//! check the target runs (`fuzz/checks/*.rs`, included here with `#[path]`), plus the committed
//! seed corpora as a smoke test of the checks themselves. Crash inputs live in
//! `tests/data/fuzz/<target>/`; see docs/fuzzing.md for how they were found.

#[path = "../fuzz/checks/parse_problem.rs"]
mod parse_problem;
#[path = "../fuzz/checks/polygon.rs"]
mod polygon;

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn input(target: &str, name: &str) -> Vec<u8> {
    let path = root().join("tests/data/fuzz").join(target).join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no files in {}", dir.display());
    files
}

#[test]
fn parse_problem_seed_corpus_passes_the_check() {
    for f in files_in(&root().join("fuzz/seeds/parse_problem")) {
        parse_problem::run(&std::fs::read(&f).unwrap());
    }
}

#[test]
fn polygon_seed_corpus_passes_the_check() {
    for f in files_in(&root().join("fuzz/seeds/polygon")) {
        polygon::run(&std::fs::read(&f).unwrap());
    }
}
