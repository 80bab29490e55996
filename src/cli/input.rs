//! Reading a problem from a file or, for the path `-`, from stdin (its syntax given by
//! `--format toml|json`, since stdin has no extension).

use std::io::Read;
use std::path::{Path, PathBuf};

use effopt::io::{parse_str, read_problem_text, Format, Limits, LoadError, Problem};

/// The syntax of a problem read from stdin (or overriding a file's extension).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Syntax {
    /// TOML 1.0.
    Toml,
    /// JSON.
    Json,
}

impl From<Syntax> for Format {
    fn from(s: Syntax) -> Format {
        match s {
            Syntax::Toml => Format::Toml,
            Syntax::Json => Format::Json,
        }
    }
}

/// A problem's text, read once, with its syntax and the name errors use for it.
pub struct Input {
    /// The name in messages: the path, or `<stdin>`.
    pub name: PathBuf,
    /// The text, read once (stdin and FIFOs cannot be read twice).
    pub text: String,
    /// The syntax.
    pub format: Format,
}

/// Whether `path` is `-`, stdin.
pub fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// The name used for `path` in messages: `<stdin>` for `-`.
pub fn name(path: &Path) -> PathBuf {
    if is_stdin(path) {
        PathBuf::from("<stdin>")
    } else {
        path.to_owned()
    }
}

/// Reads `path` (stdin for `-`) once, within the default size limit.
///
/// The syntax is `format` when given, else the file's extension; stdin without `format` is
/// refused (a [`LoadError::Read`] that says to pass `--format`).
pub fn read(path: &Path, format: Option<Syntax>) -> Result<Input, LoadError> {
    let name = name(path);
    let limits = Limits::default();
    let text = if is_stdin(path) {
        if format.is_none() {
            return Err(LoadError::Read {
                file: name,
                source: std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    "stdin has no extension to tell its syntax; pass --format toml or --format json",
                ),
            });
        }
        read_stdin(&name, &limits)?
    } else {
        read_problem_text(path, &limits)?
    };
    let format = match format {
        Some(s) => s.into(),
        None => Format::from_path(path)
            .ok_or_else(|| LoadError::UnknownFormat { file: name.clone() })?,
    };
    Ok(Input { name, text, format })
}

/// Reads and validates a problem from `path` (stdin for `-`); the input is kept for copies.
pub fn load(path: &Path, format: Option<Syntax>) -> Result<(Problem, Input), LoadError> {
    let input = read(path, format)?;
    let problem = parse_str(&input.text, input.format, &input.name)?;
    Ok((problem, input))
}

/// Reads stdin to its end, at most `limits.max_file_bytes` bytes.
fn read_stdin(name: &Path, limits: &Limits) -> Result<String, LoadError> {
    let read_err = |source| LoadError::Read {
        file: name.to_owned(),
        source,
    };
    let limit = limits.max_file_bytes;
    let mut bytes = Vec::new();
    std::io::stdin()
        .lock()
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(read_err)?;
    if bytes.len() as u64 > limit {
        return Err(LoadError::FileTooLarge {
            file: name.to_owned(),
            size: bytes.len() as u64,
            limit,
        });
    }
    String::from_utf8(bytes).map_err(|e| {
        read_err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("stdin is not UTF-8 text ({e})"),
        ))
    })
}

/// Refuses `-` given more than once (stdin can be read once): the message, or `None`.
pub fn stdin_twice(paths: &[PathBuf]) -> Option<String> {
    (paths.iter().filter(|p| is_stdin(p)).count() > 1)
        .then(|| "`-` (stdin) is given more than once; stdin can be read once".to_owned())
}
