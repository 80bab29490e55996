//! libFuzzer target: the problem parser with validation, TOML and JSON (see
//! `fuzz/checks/parse_problem.rs` for the input and the invariants).
#![no_main]

#[path = "../checks/parse_problem.rs"]
mod check;

libfuzzer_sys::fuzz_target!(|data: &[u8]| check::run(data));
