//! The `parse_problem` fuzz check, shared by `fuzz/fuzz_targets/parse_problem.rs` and
//! `tests/fuzz_regressions.rs` (both include this file with `#[path]`), so that a crash input
//! replays the same code path in the normal test suite.
//!
//! The input is any byte string; it is read as UTF-8 (invalid sequences replaced, so every input
//! reaches the parser) and parsed and validated as TOML and as JSON with the default
//! `LoadOptions`. Invariants:
//! - no panic, no hang (libFuzzer's `-timeout` catches the latter);
//! - an error names the file it was given, and any line:column it reports lies in the text;
//! - an accepted problem has only finite numbers (issue 7: NaN and infinities are refused
//!   anywhere), positive finite polygon areas, and in-range edge indices and `t`.

use effopt::io::{parse_str_with, Format, LoadOptions, Problem};
use std::path::Path;

/// Runs the check on one input; panics when an invariant fails. Known findings still open
/// (docs/fuzzing.md) are tolerated so that the fuzzer looks for others; [`run_strict`] does not.
pub fn run(data: &[u8]) {
    run_with(data, false);
}

/// [`run`] without tolerating the known findings (the regression tests use it).
#[allow(dead_code)] // used by tests/fuzz_regressions.rs, not by the fuzz target
pub fn run_strict(data: &[u8]) {
    run_with(data, true);
}

fn run_with(data: &[u8], strict: bool) {
    let text = String::from_utf8_lossy(data);
    let options = LoadOptions::default();
    for (format, name) in [(Format::Toml, "fuzz.toml"), (Format::Json, "fuzz.json")] {
        let path = Path::new(name);
        match parse_str_with(&text, format, path, &options) {
            Ok(problem) => check_problem(&problem),
            Err(err) => {
                assert_eq!(err.file(), path, "error names another file: {err}");
                let shown = err.to_string();
                assert!(
                    shown.starts_with(name),
                    "message does not start with the file: {shown}"
                );
                if let Some(loc) = err.location() {
                    let lines = text.lines().count().max(1);
                    // Known finding (docs/fuzzing.md, finding 5): serde_json's column 0 (an
                    // error before the line's first character) is passed through.
                    let column_ok = loc.column >= 1 || (!strict && format == Format::Json);
                    assert!(
                        loc.line >= 1 && loc.line <= lines + 1 && column_ok,
                        "location {}:{} outside a text of {lines} lines: {shown}",
                        loc.line,
                        loc.column
                    );
                }
            }
        }
    }
}

fn check_problem(problem: &Problem) {
    // The user's free-text name may spell "NaN"; every other field is checked through Debug.
    let mut unnamed = problem.clone();
    match &mut unnamed {
        Problem::Contact(p) => p.name = None,
        Problem::Grasp(p) => p.name = None,
        Problem::GraspQuality(_) => {}
    }
    let shown = format!("{unnamed:?}");
    assert!(
        !has_non_finite(&shown),
        "an accepted problem holds a non-finite number: {shown}"
    );
    let polygons: Vec<&effopt::geometry::Polygon> = match problem {
        Problem::Contact(p) => p
            .steps
            .iter()
            .map(|s| &*s.object)
            .chain(p.obstacles.iter())
            .collect(),
        Problem::GraspQuality(p) => p.objects.iter().map(|o| &o.object.polygon).collect(),
        Problem::Grasp(p) => p.objects.iter().map(|o| &o.object.polygon).collect(),
    };
    for poly in polygons {
        let a = poly.area();
        assert!(a.is_finite() && a > 0.0, "accepted polygon with area {a}");
    }
    let objects: Vec<&effopt::grasp::problem::GraspObject> = match problem {
        Problem::Contact(p) => {
            assert!(
                !p.steps.is_empty(),
                "an accepted contact problem without steps"
            );
            let n = p.steps[0].contacts.len();
            assert!(p.steps.iter().all(|s| s.contacts.len() == n));
            assert!(p.steps.iter().all(|s| s.h.is_finite() && s.h > 0.0));
            Vec::new()
        }
        Problem::GraspQuality(p) => p.objects.iter().map(|o| &o.object).collect(),
        Problem::Grasp(p) => p.objects.iter().map(|o| &o.object).collect(),
    };
    for o in objects {
        for c in &o.contacts {
            assert!(
                c.edge < o.polygon.len(),
                "edge {} of {}",
                c.edge,
                o.polygon.len()
            );
            assert!((0.0..=1.0).contains(&c.t), "t = {}", c.t);
        }
    }
}

/// True when Debug output shows a `NaN` or `inf` number token (not part of a longer word).
fn has_non_finite(s: &str) -> bool {
    let b = s.as_bytes();
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_' || c == b'"';
    for pat in ["NaN", "inf"] {
        let mut from = 0;
        while let Some(i) = s[from..].find(pat) {
            let at = from + i;
            let end = at + pat.len();
            let before_ok = at == 0 || !word(b[at - 1]);
            let after_ok = end == b.len() || !word(b[end]);
            if before_ok && after_ok {
                return true;
            }
            from = end;
        }
    }
    false
}
