//! The front end shared by both formats: syntax, the `kind` dispatch, serde with field paths,
//! and mapping a field path back to a line and column of the text.
//!
//! TOML keeps a span for every value (`toml::de::DeTable`); JSON has none after parsing, so a
//! small scanner over the (already validated) JSON text finds the value at a path. Either way
//! the location is looked up only when an error is reported, so valid files pay nothing.

use serde::de::DeserializeOwned;
use std::path::Path;
use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::error::{one_of, FieldPath, Issue, LoadError, Location, Segment};
use super::json_syntax::{strip_json_position, syntax_error};
use super::raw::KindProbe;
use super::Format;

/// The three problem kinds, as written in `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Contact,
    GraspQuality,
    Grasp,
}

const KINDS: [&str; 3] = ["contact", "grasp-quality", "grasp"];

/// The text of one file and how to report errors about it.
pub(crate) struct Source<'a> {
    pub(crate) text: &'a str,
    pub(crate) format: Format,
    pub(crate) file: &'a Path,
}

/// A parsed document ready for typed deserialization.
pub(crate) enum Document<'a> {
    Toml(Spanned<DeTable<'a>>),
    Json,
}

impl<'a> Source<'a> {
    /// Checks the syntax, rejects non-finite numbers (TOML has `nan` and `inf` literals) and
    /// reads `kind`.
    pub(crate) fn open(&self) -> Result<(Document<'a>, Kind), LoadError> {
        match self.format {
            Format::Toml => {
                let table = DeTable::parse(self.text).map_err(|e| LoadError::Syntax {
                    file: self.file.to_owned(),
                    location: e.span().map(|s| Location::from_offset(self.text, s.start)),
                    message: e.message().trim().to_owned(),
                })?;
                if let Some((path, span, finite)) = first_out_of_range(table.get_ref()) {
                    return Err(self.at_offset(out_of_range_issue(&path, finite), Some(span)));
                }
                let kind = match table.get_ref().get("kind") {
                    None => Err(None),
                    Some(v) => match v.get_ref() {
                        DeValue::String(s) => Ok(s.to_string()),
                        other => Err(Some(other.type_str())),
                    },
                };
                let kind = self.kind(kind)?;
                Ok((Document::Toml(table), kind))
            }
            Format::Json => {
                // A derived struct would also accept an array, so look at the text itself.
                let first = self.text.trim_start_matches([' ', '\t', '\n', '\r']);
                if !first.is_empty() && !first.starts_with('{') {
                    // Still report a syntax error first when the text is not JSON at all.
                    if let Err(e) = serde_json::from_str::<serde::de::IgnoredAny>(self.text) {
                        return Err(syntax_error(self.file, self.text, &e));
                    }
                    let offset = self.text.len() - first.len();
                    return Err(self.at_offset(
                        Issue::new(
                            &FieldPath::root(),
                            "the top level is not an object",
                            "a JSON object { \"kind\": ..., ... }",
                        ),
                        Some(offset),
                    ));
                }
                let probe: KindProbe = serde_json::from_str(self.text).map_err(|e| {
                    if e.is_data() {
                        self.invalid(
                            &FieldPath::root(),
                            (e.line() > 0).then_some(Location {
                                line: e.line(),
                                column: e.column().max(1),
                            }),
                            "the top level is not an object",
                            "a JSON object { \"kind\": ..., ... }",
                        )
                    } else {
                        syntax_error(self.file, self.text, &e)
                    }
                })?;
                let kind = match probe.kind {
                    None => Err(None),
                    Some(serde_json::Value::String(s)) => Ok(s),
                    Some(serde_json::Value::Null) => Err(Some("null")),
                    Some(serde_json::Value::Bool(_)) => Err(Some("boolean")),
                    Some(serde_json::Value::Number(_)) => Err(Some("number")),
                    Some(serde_json::Value::Array(_)) => Err(Some("array")),
                    Some(serde_json::Value::Object(_)) => Err(Some("object")),
                };
                let kind = self.kind(kind)?;
                if let Ok(value) = serde_json::from_str::<serde_json::Value>(self.text) {
                    if let Some(path) = json_out_of_range(&value, &FieldPath::root()) {
                        return Err(self.error(out_of_range_issue(&path, true)));
                    }
                }
                Ok((Document::Json, kind))
            }
        }
    }

    fn kind(&self, kind: Result<String, Option<&str>>) -> Result<Kind, LoadError> {
        let field = FieldPath::root().key("kind");
        let expected = "`kind = \"contact\"`, `\"grasp-quality\"` or `\"grasp\"`";
        match kind {
            Ok(s) => match s.as_str() {
                "contact" => Ok(Kind::Contact),
                "grasp-quality" => Ok(Kind::GraspQuality),
                "grasp" => Ok(Kind::Grasp),
                other => Err(self.error(Issue::new(
                    &field,
                    format!("unknown problem kind `{other}`"),
                    one_of(other, &KINDS),
                ))),
            },
            Err(None) => Err(self.error(Issue::new(
                &FieldPath::root(),
                "the field `kind` is missing, so the problem type is unknown",
                format!("{expected} at the top of the file"),
            ))),
            Err(Some(t)) => Err(self.error(Issue::new(
                &field,
                format!("`kind` is a {t}, not a string"),
                expected,
            ))),
        }
    }

    /// Deserializes the raw type `T`, turning serde's errors into [`LoadError::Invalid`] with
    /// the field path (from `serde_path_to_error`) and the best location known.
    pub(crate) fn deserialize<T: DeserializeOwned>(
        &self,
        doc: Document<'a>,
    ) -> Result<T, LoadError> {
        match doc {
            Document::Toml(table) => {
                let de = toml::Deserializer::from(table);
                serde_path_to_error::deserialize(de).map_err(|e| {
                    let span = e.inner().span().map(|s| s.start);
                    let path = convert_path(e.path());
                    let message = e.inner().message().to_owned();
                    self.serde_error(path, &message, span, None)
                })
            }
            Document::Json => {
                let mut de = serde_json::Deserializer::from_str(self.text);
                serde_path_to_error::deserialize(&mut de).map_err(|e| {
                    let inner = e.inner();
                    let pos = (inner.line() > 0).then_some(Location {
                        line: inner.line(),
                        column: inner.column().max(1),
                    });
                    let path = convert_path(e.path());
                    let message = strip_json_position(&inner.to_string());
                    self.serde_error(path, &message, None, pos)
                })
            }
        }
    }

    fn serde_error(
        &self,
        mut path: FieldPath,
        message: &str,
        span: Option<usize>,
        json_pos: Option<Location>,
    ) -> LoadError {
        let (problem, expected) = if let Some(name) = between(message, "unknown field `", "`") {
            let known = backticked(message.split_once("expected").map_or("", |(_, r)| r));
            if path.0.last() != Some(&Segment::Key(name.to_owned())) {
                path = path.key(name);
            }
            let expected = if known.is_empty() {
                "no further fields here (remove it)".to_owned()
            } else {
                format!("{} (or remove the field)", one_of(name, &known))
            };
            (format!("unknown field `{name}`"), expected)
        } else if let Some(name) = between(message, "missing field `", "`") {
            let problem = format!("the required field `{name}` is missing");
            path = path.key(name);
            (
                problem,
                format!("a value for `{name}` (see docs/problem-format.md)"),
            )
        } else if message.starts_with("number out of range") {
            (
                "the number is too large for a 64-bit float".to_owned(),
                "a finite number".to_owned(),
            )
        } else if let Some((p, _)) = message
            .split_once(", expected ")
            .filter(|(_, x)| matches!(*x, "i64" | "u64" | "i32" | "u32" | "usize"))
        {
            // An index or count: say so in words, not in Rust's type name.
            let name = last_key(&path);
            let got = p.strip_prefix("invalid type: ").unwrap_or(p);
            // An entry of a list (`contacts = [1.0]`) is asked for inside its brackets.
            let (whose, what, value) = match path.0.last() {
                Some(Segment::Index(_)) => ("each entry of ", "a list of whole numbers", "[0, 3]"),
                _ => ("", "a whole number", "3"),
            };
            let example = match self.format {
                Format::Toml => format!("`{name} = {value}`"),
                Format::Json => format!("`\"{name}\": {value}`"),
            };
            (
                format!("{whose}{name} must be a whole number, not {got}"),
                format!("{what}, e.g. {example}"),
            )
        } else if let Some((p, _)) = message
            .split_once(", expected ")
            .filter(|(_, x)| matches!(*x, "f64" | "f32"))
        {
            // A number given as text (`angle = "0.5"`) or as a truth value: say so in words.
            let name = last_key(&path);
            let got = p.strip_prefix("invalid type: ").unwrap_or(p);
            let (whose, what, value) = match path.0.last() {
                Some(Segment::Index(_)) => ("each entry of ", "a list of numbers", "[0.5, 1]"),
                _ => ("", "a number (no quotes)", "0.5"),
            };
            let example = match self.format {
                Format::Toml => format!("`{name} = {value}`"),
                Format::Json => format!("`\"{name}\": {value}`"),
            };
            (
                format!("{whose}{name} must be a number, not {got}"),
                format!("{what}, e.g. {example}"),
            )
        } else if let Some((p, x)) = message
            .split_once(", expected ")
            .filter(|(_, x)| matches!(*x, "a sequence" | "a boolean"))
        {
            // A list or a truth value: say how it is written, not serde's name for it.
            let name = last_key(&path);
            let (sep, key) = match self.format {
                Format::Toml => (" = ", name.clone()),
                Format::Json => (": ", format!("\"{name}\"")),
            };
            let expected = if x == "a boolean" {
                format!("`true` or `false` (no quotes), e.g. `{key}{sep}true`")
            } else {
                format!("a list in square brackets, e.g. `{key}{sep}[...]`, even of one entry")
            };
            (p.to_owned(), expected)
        } else if let Some((p, x)) = message.split_once(", expected ") {
            (p.to_owned(), x.to_owned())
        } else {
            (
                message.to_owned(),
                "a value of the form documented in docs/problem-format.md".to_owned(),
            )
        };
        let issue = Issue {
            field: path,
            problem,
            expected,
        };
        match self.format {
            Format::Toml => match span {
                Some(s) => self.at_offset(issue, Some(s)),
                None => self.error(issue),
            },
            // The scanner gives the start of the value (or of the enclosing value, e.g. the
            // object that misses a field); serde_json's own position is after the value.
            Format::Json => match json_locate(self.text, issue.field.segments()) {
                Some((off, _)) => self.at_offset(issue, Some(off)),
                None => self.invalid(&issue.field, json_pos, &issue.problem, &issue.expected),
            },
        }
    }

    /// The error for `issue`, located at the value its path names (or the nearest enclosing
    /// value the file has).
    pub(crate) fn error(&self, issue: Issue) -> LoadError {
        let offset = match self.format {
            Format::Toml => toml_locate(self.text, issue.field.segments()),
            Format::Json => json_locate(self.text, issue.field.segments()).map(|(o, _)| o),
        };
        self.at_offset(issue, offset)
    }

    fn at_offset(&self, issue: Issue, offset: Option<usize>) -> LoadError {
        let location = offset.map(|o| Location::from_offset(self.text, o));
        self.invalid(&issue.field, location, &issue.problem, &issue.expected)
    }

    fn invalid(
        &self,
        field: &FieldPath,
        location: Option<Location>,
        problem: &str,
        expected: &str,
    ) -> LoadError {
        LoadError::Invalid {
            file: self.file.to_owned(),
            field: field.clone(),
            location,
            problem: problem.to_owned(),
            expected: expected.to_owned(),
        }
    }
}

fn convert_path(p: &serde_path_to_error::Path) -> FieldPath {
    let mut out = FieldPath::root();
    for s in p.iter() {
        match s {
            serde_path_to_error::Segment::Seq { index } => out.0.push(Segment::Index(*index)),
            serde_path_to_error::Segment::Map { key } => out.0.push(Segment::Key(key.clone())),
            serde_path_to_error::Segment::Enum { variant } => {
                out.0.push(Segment::Key(variant.clone()))
            }
            serde_path_to_error::Segment::Unknown => break,
        }
    }
    out
}

/// serde_json appends " at line L column C" to its messages; the location is reported apart.
fn between<'m>(msg: &'m str, start: &str, end: &str) -> Option<&'m str> {
    let i = msg.find(start)? + start.len();
    let j = msg[i..].find(end)? + i;
    Some(&msg[i..j])
}

fn backticked(s: &str) -> Vec<&str> {
    s.split('`').skip(1).step_by(2).collect()
}

/// The largest magnitude a number in a problem file may have. Coordinates are squared and
/// summed (distances, norms, areas); below `1e150` those stay far from `f64`'s overflow at
/// `1.8e308`, so that every figure computed from a valid file is finite. Larger numbers are
/// refused with the field's path, like NaN and infinities.
pub const MAX_MAGNITUDE: f64 = 1e150;

/// The issue for a number that is not finite (`finite == false`) or above [`MAX_MAGNITUDE`].
fn out_of_range_issue(path: &FieldPath, finite: bool) -> Issue {
    crate::problem::out_of_range(path, finite)
}

/// The first float that is NaN, infinite or above [`MAX_MAGNITUDE`] (depth first, in key
/// order), with its path, byte offset and whether it is finite.
fn first_out_of_range(table: &DeTable<'_>) -> Option<(FieldPath, usize, bool)> {
    fn walk(v: &Spanned<DeValue<'_>>, path: &FieldPath) -> Option<(FieldPath, usize, bool)> {
        match v.get_ref() {
            DeValue::Float(f) => {
                let x = f.as_str().parse::<f64>();
                let finite = x.as_ref().is_ok_and(|x| x.is_finite());
                let in_range = x.is_ok_and(|x| x.abs() <= MAX_MAGNITUDE);
                (!in_range).then(|| (path.clone(), v.span().start, finite))
            }
            DeValue::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, e)| walk(e, &path.index(i))),
            DeValue::Table(t) => table_walk(t, path),
            _ => None,
        }
    }
    fn table_walk(t: &DeTable<'_>, path: &FieldPath) -> Option<(FieldPath, usize, bool)> {
        t.iter().find_map(|(k, v)| walk(v, &path.key(k.get_ref())))
    }
    table_walk(table, &FieldPath::root())
}

/// The path of the first JSON number above [`MAX_MAGNITUDE`] (JSON has no NaN or infinity,
/// and a number beyond `f64` is a syntax error already).
fn json_out_of_range(v: &serde_json::Value, path: &FieldPath) -> Option<FieldPath> {
    match v {
        serde_json::Value::Number(n) => n
            .as_f64()
            .is_some_and(|x| x.abs() > MAX_MAGNITUDE)
            .then(|| path.clone()),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, e)| json_out_of_range(e, &path.index(i))),
        serde_json::Value::Object(o) => o
            .iter()
            .find_map(|(k, e)| json_out_of_range(e, &path.key(k))),
        _ => None,
    }
}

/// The byte offset of the value at `path` in a TOML text, or of the deepest enclosing value
/// found.
fn toml_locate(text: &str, path: &[Segment]) -> Option<usize> {
    let root = DeTable::parse(text).ok()?;
    let mut offset = root.span().start;
    let mut current: Option<&Spanned<DeValue<'_>>> = None;
    let mut table = Some(root.get_ref());
    for seg in path {
        let next = match (seg, table, current.map(|c| c.get_ref())) {
            (Segment::Key(k), Some(t), _) => t
                .iter()
                .find(|(key, _)| key.get_ref().as_ref() == k.as_str())
                .map(|(_, v)| v),
            (Segment::Index(i), None, Some(DeValue::Array(a))) => a.get(*i),
            _ => None,
        };
        let Some(next) = next else { break };
        offset = next.span().start;
        table = next.get_ref().as_table();
        current = Some(next);
    }
    Some(offset)
}

/// The byte offset of the value at `path` in a JSON text and whether the whole path was found
/// (else the offset is that of the deepest enclosing value). `None` when the text is not JSON
/// where the scan goes.
fn json_locate(text: &str, path: &[Segment]) -> Option<(usize, bool)> {
    let b = text.as_bytes();
    let mut pos = skip_ws(b, 0);
    for seg in path {
        let found = match seg {
            Segment::Key(k) => json_member(text, pos, k)?,
            Segment::Index(i) => json_element(b, pos, *i)?,
        };
        match found {
            Some(p) => pos = p,
            None => return Some((pos, false)),
        }
    }
    Some((pos, true))
}

fn skip_ws(b: &[u8], mut pos: usize) -> usize {
    while pos < b.len() && matches!(b[pos], b' ' | b'\t' | b'\n' | b'\r') {
        pos += 1;
    }
    pos
}

/// The end (exclusive) of the string starting at `pos` (a `"`).
fn skip_string(b: &[u8], pos: usize) -> Option<usize> {
    let mut i = pos + 1;
    while i < b.len() {
        match b[i] {
            b'\\' => i += 2,
            b'"' => return Some(i + 1),
            _ => i += 1,
        }
    }
    None
}

/// The end (exclusive) of the value starting at `pos`.
fn skip_value(b: &[u8], pos: usize) -> Option<usize> {
    match *b.get(pos)? {
        b'"' => skip_string(b, pos),
        open @ (b'[' | b'{') => {
            let close = if open == b'[' { b']' } else { b'}' };
            let mut i = skip_ws(b, pos + 1);
            if b.get(i) == Some(&close) {
                return Some(i + 1);
            }
            loop {
                if open == b'{' {
                    i = skip_ws(b, skip_string(b, i)?);
                    if b.get(i) != Some(&b':') {
                        return None;
                    }
                    i = skip_ws(b, i + 1);
                }
                i = skip_ws(b, skip_value(b, i)?);
                match b.get(i)? {
                    b',' => i = skip_ws(b, i + 1),
                    c if *c == close => return Some(i + 1),
                    _ => return None,
                }
            }
        }
        _ => {
            let mut i = pos;
            while i < b.len() && !matches!(b[i], b',' | b']' | b'}' | b' ' | b'\t' | b'\n' | b'\r')
            {
                i += 1;
            }
            Some(i)
        }
    }
}

/// In the object at `pos`, the offset of member `key`'s value (`Some(None)`: not there).
fn json_member(text: &str, pos: usize, key: &str) -> Option<Option<usize>> {
    let b = text.as_bytes();
    if b.get(pos) != Some(&b'{') {
        return Some(None);
    }
    let mut i = skip_ws(b, pos + 1);
    if b.get(i) == Some(&b'}') {
        return Some(None);
    }
    loop {
        let end = skip_string(b, i)?;
        let name: String = serde_json::from_str(text.get(i..end)?).ok()?;
        i = skip_ws(b, end);
        if b.get(i) != Some(&b':') {
            return None;
        }
        i = skip_ws(b, i + 1);
        if name == key {
            return Some(Some(i));
        }
        i = skip_ws(b, skip_value(b, i)?);
        match b.get(i)? {
            b',' => i = skip_ws(b, i + 1),
            _ => return Some(None),
        }
    }
}

/// In the array at `pos`, the offset of element `index` (`Some(None)`: not there).
fn json_element(b: &[u8], pos: usize, index: usize) -> Option<Option<usize>> {
    if b.get(pos) != Some(&b'[') {
        return Some(None);
    }
    let mut i = skip_ws(b, pos + 1);
    if b.get(i) == Some(&b']') {
        return Some(None);
    }
    for _ in 0..index {
        i = skip_ws(b, skip_value(b, i)?);
        match b.get(i)? {
            b',' => i = skip_ws(b, i + 1),
            _ => return Some(None),
        }
    }
    Some(Some(i))
}

/// The name of the innermost field of `path` (`contacts` for `cost[0].contacts[1]`), or "the
/// value" at the top level.
fn last_key(path: &FieldPath) -> String {
    path.0
        .iter()
        .rev()
        .find_map(|s| match s {
            Segment::Key(k) => Some(k.clone()),
            Segment::Index(_) => None,
        })
        .unwrap_or_else(|| "the value".to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segs(p: &FieldPath) -> &[Segment] {
        p.segments()
    }

    #[test]
    fn json_scanner_finds_nested_values() {
        let text = "{\n \"a\": [1, {\"b\": \"x\\\"y\", \"c\": [[0, 1], [2, 3]]}]\n}";
        let p = FieldPath::root().key("a").index(1).key("c").index(1);
        let (off, full) = json_locate(text, segs(&p)).unwrap();
        assert!(full);
        assert_eq!(&text[off..off + 6], "[2, 3]");
        let missing = FieldPath::root().key("a").index(1).key("zzz");
        let (off, full) = json_locate(text, segs(&missing)).unwrap();
        assert!(!full);
        assert_eq!(&text[off..off + 5], "{\"b\":");
    }

    #[test]
    fn toml_locator_walks_arrays_of_tables() {
        let text = "kind = \"x\"\n[[steps]]\npose = [0, 0, 0]\n[[steps]]\npose = [1, 2, 3]\n";
        let p = FieldPath::root().key("steps").index(1).key("pose").index(2);
        let off = toml_locate(text, segs(&p)).unwrap();
        assert_eq!(&text[off..off + 1], "3");
        assert_eq!(
            Location::from_offset(text, off),
            Location {
                line: 5,
                column: 15
            }
        );
    }
}
