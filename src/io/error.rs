//! The error of loading a problem file ([`LoadError`]), field paths and source locations.
//!
//! Every message names the file, the field's path (`steps[3].contacts[1].tangent`), the line and
//! column where the parser knows them, what is wrong and what was expected, so that the person
//! or script that wrote the file can fix it without reading the code.

use std::fmt;
use std::path::PathBuf;

use thiserror::Error;

pub use crate::problem::{FieldPath, Segment};

/// A position in the file's text: 1-based line and 1-based column (in characters).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1, counted in characters (not bytes).
    pub column: usize,
}

impl Location {
    /// The location of byte offset `offset` of `text` (clamped to the text's length and to a
    /// character boundary).
    pub fn from_offset(text: &str, offset: usize) -> Self {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.bytes().filter(|&b| b == b'\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Self { line, column }
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// `file:line:column` or just `file` when the location is unknown.
struct At<'a>(&'a PathBuf, &'a Option<Location>);

impl fmt::Display for At<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.1 {
            Some(l) => write!(f, "{}:{}", self.0.display(), l),
            None => write!(f, "{}", self.0.display()),
        }
    }
}

/// Why a problem file could not be loaded.
///
/// The `Display` text is meant for the person who wrote the file: it names the file, the field,
/// the line and column when known, what is wrong and what to write instead.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LoadError {
    /// The file could not be read (missing, unreadable, not UTF-8).
    #[error("{}: cannot read the problem file: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is larger than [`crate::io::Limits::max_file_bytes`]; checked before reading.
    #[error(
        "{}: the file has {size} bytes, more than the limit of {limit} bytes; \
         split the problem or raise Limits::max_file_bytes",
        file.display()
    )]
    FileTooLarge {
        /// The file.
        file: PathBuf,
        /// Its size in bytes.
        size: u64,
        /// The limit in bytes.
        limit: u64,
    },
    /// The file name does not end in `.toml` or `.json`, so the format is unknown.
    #[error(
        "{}: unknown problem file format; name the file *.toml or *.json",
        file.display()
    )]
    UnknownFormat {
        /// The file.
        file: PathBuf,
    },
    /// The text is not valid TOML or JSON.
    #[error(
        "{}: syntax error: {message}; fix the syntax at that place",
        At(file, location)
    )]
    Syntax {
        /// The file.
        file: PathBuf,
        /// Where the parser stopped, when it says.
        location: Option<Location>,
        /// The parser's description.
        message: String,
    },
    /// The text parses but a field is missing, unknown, of the wrong type or has an invalid
    /// value (including the semantic checks of thesis Sec. 2.1.1).
    #[error("{}: {field}: {problem}; expected {expected}", At(file, location))]
    Invalid {
        /// The file.
        file: PathBuf,
        /// The path of the offending field, e.g. `steps[3].contacts[1].tangent`.
        field: FieldPath,
        /// The line and column of the field's value (or of the nearest enclosing value that the
        /// file contains), when known.
        location: Option<Location>,
        /// What is wrong.
        problem: String,
        /// What would be accepted (with a "did you mean" hint where a known name is close).
        expected: String,
    },
}

impl LoadError {
    /// The offending field's path, for [`LoadError::Invalid`].
    pub fn field(&self) -> Option<&FieldPath> {
        match self {
            LoadError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }

    /// The line and column, where known.
    pub fn location(&self) -> Option<Location> {
        match self {
            LoadError::Invalid { location, .. } | LoadError::Syntax { location, .. } => *location,
            _ => None,
        }
    }

    /// The file the error is about.
    pub fn file(&self) -> &std::path::Path {
        match self {
            LoadError::Read { file, .. }
            | LoadError::FileTooLarge { file, .. }
            | LoadError::UnknownFormat { file }
            | LoadError::Syntax { file, .. }
            | LoadError::Invalid { file, .. } => file,
        }
    }
}

/// A validation failure before the file and location are attached: the domain's own
/// [`crate::problem::ProblemError`].
pub(crate) type Issue = crate::problem::ProblemError;

/// The known name closest to `word`, when it is close enough to be a likely typo.
pub(crate) fn closest<'a>(word: &str, known: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    known
        .iter()
        .map(|k| (strsim::damerau_levenshtein(word, k), *k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

/// "one of `a`, `b`, `c`" plus a "did you mean" hint for `word`.
pub(crate) fn one_of(word: &str, known: &[&str]) -> String {
    let list = known
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ");
    match closest(word, known) {
        Some(k) => format!("one of {list} (did you mean `{k}`?)"),
        None => format!("one of {list}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_display_like_the_file() {
        let p = FieldPath::root()
            .key("steps")
            .index(3)
            .key("contacts")
            .index(1)
            .key("tangent");
        assert_eq!(p.to_string(), "steps[3].contacts[1].tangent");
        assert_eq!(FieldPath::root().to_string(), "(top level)");
    }

    #[test]
    fn locations_count_lines_and_characters() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(
            Location::from_offset(text, 0),
            Location { line: 1, column: 1 }
        );
        let off = text.find('=').unwrap();
        assert_eq!(Location::from_offset(text, off).line, 1);
        let off2 = text.rfind('=').unwrap();
        assert_eq!(
            Location::from_offset(text, off2),
            Location { line: 2, column: 4 }
        );
    }

    #[test]
    fn hints_only_close_names() {
        assert_eq!(closest("tangnet", &["point", "tangent"]), Some("tangent"));
        assert_eq!(closest("colour", &["point", "tangent"]), None);
        assert!(one_of("proximty", &["proximity", "motion"]).contains("did you mean `proximity`"));
    }
}
