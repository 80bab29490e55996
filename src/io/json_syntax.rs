//! Syntax errors of JSON problem files: serde_json's message without its position (the
//! location is reported apart), with a hint where the parser stopped at a `}` or `]` that
//! follows a comma (JSON, unlike TOML's inline arrays, allows no trailing comma).

use std::path::Path;

use super::error::{LoadError, Location};

/// serde_json's message without its trailing ` at line L column C`.
pub(crate) fn strip_json_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_owned(),
        None => msg.to_owned(),
    }
}

/// The [`LoadError::Syntax`] of `e`, an error of serde_json's parser on `text` of `file`.
pub(crate) fn syntax_error(file: &Path, text: &str, e: &serde_json::Error) -> LoadError {
    let location = (e.line() > 0).then_some(Location {
        line: e.line(),
        column: e.column().max(1),
    });
    let mut message = strip_json_position(&e.to_string());
    if location.is_some_and(|l| trailing_comma(text, l)) {
        message.push_str(" (a comma before `}` or `]`: JSON allows no trailing comma; remove it)");
    }
    LoadError::Syntax {
        file: file.to_owned(),
        location,
        message,
    }
}

/// Whether the parser stopped (at `at`, serde_json's line and byte column) on a `}` or `]`
/// whose previous non-blank character is a comma.
fn trailing_comma(text: &str, at: Location) -> bool {
    let lines: Vec<&str> = text.split('\n').collect();
    let Some(line) = lines.get(at.line - 1) else {
        return false;
    };
    let col = (at.column - 1).min(line.len());
    let (head, rest) = match (line.get(..col), line.get(col..)) {
        (Some(h), Some(r)) => (h, r),
        _ => return false,
    };
    if !rest.trim_start().starts_with(['}', ']']) {
        return false;
    }
    let head = head.trim_end();
    let before = if head.is_empty() {
        lines[..at.line - 1]
            .iter()
            .map(|l| l.trim_end())
            .rfind(|l| !l.is_empty())
            .unwrap_or("")
    } else {
        head
    };
    before.ends_with(',')
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(text: &str) -> String {
        let e = serde_json::from_str::<serde_json::Value>(text).unwrap_err();
        syntax_error(Path::new("p.json"), text, &e).to_string()
    }

    #[test]
    fn a_trailing_comma_in_an_object_or_a_list_is_named() {
        assert!(message("{ \"a\": 1, }").contains("JSON allows no trailing comma"));
        assert!(message("{ \"a\": [1, 2,\n  ]\n}").contains("JSON allows no trailing comma"));
        assert!(message("{ \"a\": 1,\n\n}").contains("JSON allows no trailing comma"));
    }

    #[test]
    fn other_syntax_errors_get_no_comma_hint() {
        let m = message("{ \"a\": 1, 5 }");
        assert!(m.contains("key must be a string"), "{m}");
        assert!(!m.contains("trailing comma"), "{m}");
        assert!(!message("{ \"a\": }").contains("trailing comma"));
        assert!(!message("{ \"a\": 1").contains("trailing comma"));
    }
}
