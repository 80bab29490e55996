//! libFuzzer target: the geometry kernel's polygon input, composite signed distance, union and
//! sweep (see `fuzz/checks/polygon.rs` for the input layout and the invariants).
#![no_main]

#[path = "../checks/polygon.rs"]
mod check;

libfuzzer_sys::fuzz_target!(|data: &[u8]| check::run(data));
