//! Problem files in, solution files out.
//!
//! [`load_problem`] reads a TOML or JSON problem file (format chosen by the extension), checks
//! it completely and returns a typed [`Problem`]; [`parse_str`] does the same for a text in
//! memory. Every failure is a [`LoadError`] naming the file, the field path
//! (`steps[3].contacts[1].tangent`), the line and column where known, and what was expected.
//! The formats, defaults, limits and shorthands are documented in `docs/problem-format.md`.
//! [`write_json_atomic`] writes results so that a crash never leaves a truncated file.
//! [`write_problem`] writes a problem (built in code, or read from a file in a shorthand, see
//! [`expand_problem`]) in the canonical file form.
//!
//! The pipeline: size check, then syntax (TOML keeps spans, and its `nan`/`inf` literals are
//! refused anywhere), then `kind`, then serde into raw types with `deny_unknown_fields` (the
//! field path comes from `serde_path_to_error`), then validation into the typed problem with the
//! semantic checks of thesis Sec. 2.1.1. Nothing is printed.
//!
//! ```
//! use effopt::io::{parse_str, Format, Problem};
//! let text = r#"
//! kind = "grasp-quality"
//! [[objects]]
//! polygon = { rectangle = [2.0, 2.0] }
//! contacts = [ { edge = 3, t = 0.5, jaw = 0 }, { edge = 1, t = 0.5, jaw = 1 } ]
//! "#;
//! let p = parse_str(text, Format::Toml, "example.toml".as_ref()).unwrap();
//! assert!(matches!(p, Problem::GraspQuality(_)));
//! let bad = text.replace("jaw = 1", "jaw = 2");
//! let err = parse_str(&bad, Format::Toml, "example.toml".as_ref()).unwrap_err();
//! assert!(err.to_string().starts_with("example.toml:5:"), "{err}");
//! assert_eq!(err.field().unwrap().to_string(), "objects[0].contacts[1].jaw");
//! ```

mod error;
mod json_syntax;
pub(crate) mod point_serde;
mod raw;
mod read;
mod serialize;
mod shorthand;
mod source;
mod validate;
mod write;

pub use error::{FieldPath, LoadError, Location, Segment};
pub use read::read_problem_text;
pub use serialize::{expand_problem, write_problem, ExpandError, WriteProblemError};
pub use source::MAX_MAGNITUDE;

use std::path::Path;
pub use write::{write_bytes_atomic, write_json_atomic, IoError};

use crate::contact::ContactProblem;
use crate::grasp::problem::{GraspProblem, GraspQualityProblem};
use source::{Document, Kind, Source};
use validate::Ctx;

/// A validated problem of any of the three kinds.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// `kind = "contact"`: a contact-trajectory problem (thesis Chapter 2).
    Contact(ContactProblem),
    /// `kind = "grasp-quality"`: a grasp-quality evaluation (thesis Sec. 3.2).
    GraspQuality(GraspQualityProblem),
    /// `kind = "grasp"`: a parallel-jaw gripper design problem (thesis Chapter 3).
    Grasp(GraspProblem),
}

/// The syntax of a problem file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// TOML 1.0 (`*.toml`).
    Toml,
    /// JSON (`*.json`).
    Json,
}

impl Format {
    /// The format named by a path's extension (`toml` or `json`, any letter case).
    pub fn from_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "toml" => Some(Format::Toml),
            "json" => Some(Format::Json),
            _ => None,
        }
    }
}

/// Size limits of problem files, refused with a [`LoadError::Invalid`] (or
/// [`LoadError::FileTooLarge`]) before anything that grows with them is built.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Limits {
    /// Largest file, in bytes, checked before reading. Default 64 MiB.
    pub max_file_bytes: u64,
    /// Most steps (`N_t + 1`) of a contact problem. Default 10 000.
    pub max_steps: usize,
    /// Most contacts per step (contact problems) or per object (grasp problems). Default 64.
    pub max_contacts_per_step: usize,
    /// Most contacts over all steps of a contact problem, `N_c (N_t + 1)`. Default 100 000.
    pub max_total_contacts: usize,
    /// Most vertices of one polygon (also the largest `regular` shorthand). Default 10 000.
    pub max_vertices: usize,
    /// Most vertices over all distinct polygons of a problem (a step object repeated from the
    /// previous step counts once). Default 50 000. (Validating a simple polygon costs time
    /// quadratic in its vertex count, about 2 s for 10 000 vertices.)
    pub max_total_vertices: usize,
    /// Most contact-against-edge checks of a contact problem: the sum over steps of `N_c`
    /// times the vertex count of the step's object (each check of thesis Sec. 2.1.1 scans the
    /// object's edges). Default 20 000 000 (well under a second).
    pub max_contact_checks: usize,
    /// Most objects of a grasp problem. Default 100.
    pub max_objects: usize,
    /// Most obstacles of a contact problem. Default 100.
    pub max_obstacles: usize,
    /// Most cost terms of a contact problem. Default 64.
    pub max_cost_terms: usize,
    /// Most restarts of a grasp design problem. Default 100 000.
    pub max_restarts: usize,
    /// Largest `solver.max_iterations`. Default 1 000 000.
    pub max_iterations: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_file_bytes: 64 * 1024 * 1024,
            max_steps: 10_000,
            max_contacts_per_step: 64,
            max_total_contacts: 100_000,
            max_vertices: 10_000,
            max_total_vertices: 50_000,
            max_contact_checks: 20_000_000,
            max_objects: 100,
            max_obstacles: 100,
            max_cost_terms: 64,
            max_restarts: 100_000,
            max_iterations: 1_000_000,
        }
    }
}

/// Tolerances of the semantic contact checks of thesis Sec. 2.1.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// A contact point is on its object's boundary when its distance to it is at most this
    /// times the diagonal of the object's bounding box; a point that close to a vertex is a
    /// vertex contact. Default 1e-6.
    pub boundary_rel: f64,
    /// Angular tolerance (as the sine of the angle): a tangent at a non-vertex contact may
    /// deviate this much from its edge, and at a vertex contact may point this much into the
    /// object. Default 1e-6.
    pub tangent_angle: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            boundary_rel: 1e-6,
            tangent_angle: 1e-6,
        }
    }
}

/// Settings of [`load_problem_with`] and [`parse_str_with`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadOptions {
    /// Size limits.
    pub limits: Limits,
    /// Tolerances of the semantic checks.
    pub tolerances: Tolerances,
    /// Read a grasp file's `[robustness]` section without expanding the objects into their
    /// perturbed copies (the original objects only).
    pub nominal: bool,
}

/// Reads, parses and validates a problem file with the default [`LoadOptions`].
///
/// # Errors
/// A [`LoadError`] for an unreadable, oversized or invalid file; its `Display` says where and
/// how to fix it.
pub fn load_problem(path: impl AsRef<Path>) -> Result<Problem, LoadError> {
    load_problem_with(path, &LoadOptions::default())
}

/// [`load_problem`] with explicit limits and tolerances.
///
/// # Errors
/// As [`load_problem`].
pub fn load_problem_with(
    path: impl AsRef<Path>,
    options: &LoadOptions,
) -> Result<Problem, LoadError> {
    let path = path.as_ref();
    let format = Format::from_path(path).ok_or_else(|| LoadError::UnknownFormat {
        file: path.to_owned(),
    })?;
    let text = read_problem_text(path, &options.limits)?;
    parse_str_with(&text, format, path, options)
}

/// Parses and validates a problem text with the default [`LoadOptions`]; `path` is only used
/// in error messages.
///
/// # Errors
/// A [`LoadError`] (never [`LoadError::Read`]) naming `path`.
pub fn parse_str(text: &str, format: Format, path: &Path) -> Result<Problem, LoadError> {
    parse_str_with(text, format, path, &LoadOptions::default())
}

/// [`parse_str`] with explicit limits and tolerances.
///
/// # Errors
/// As [`parse_str`]; a text longer than `max_file_bytes` is refused too.
pub fn parse_str_with(
    text: &str,
    format: Format,
    path: &Path,
    options: &LoadOptions,
) -> Result<Problem, LoadError> {
    let limit = options.limits.max_file_bytes;
    if text.len() as u64 > limit {
        return Err(LoadError::FileTooLarge {
            file: path.to_owned(),
            size: text.len() as u64,
            limit,
        });
    }
    let src = Source {
        text,
        format,
        file: path,
    };
    let (doc, kind) = src.open()?;
    let mut ctx = Ctx::new(&options.limits, &options.tolerances);
    let checked = match kind {
        Kind::Contact => {
            // The layout keys, read before the typed pass consumes the document: a file that
            // mixes `[[steps]]` with the shorthand is told so even when a step is incomplete.
            let toml_layout = match &doc {
                Document::Toml(t) => {
                    Some(shorthand::LAYOUT_KEYS.map(|k| t.get_ref().get(k).is_some()))
                }
                Document::Json => None,
            };
            let raw = src.deserialize(doc).map_err(|e| {
                let given = toml_layout.unwrap_or_else(|| json_layout(text));
                let shorthand: Vec<&str> = (1..given.len())
                    .filter(|&j| given[j])
                    .map(|j| shorthand::LAYOUT_KEYS[j])
                    .collect();
                shorthand::mixed_layout(given[0], &shorthand).map_or(e, |issue| src.error(issue))
            })?;
            validate::contact_problem(&raw, &mut ctx).map(Problem::Contact)
        }
        Kind::GraspQuality => {
            let raw = src.deserialize(doc)?;
            validate::grasp_quality_problem(&raw, &mut ctx).map(Problem::GraspQuality)
        }
        Kind::Grasp => {
            let raw = src.deserialize(doc)?;
            validate::grasp_problem(&raw, &mut ctx).and_then(|p| {
                Ok(Problem::Grasp(match validate::variations(&raw, &ctx)? {
                    Some(v) if !options.nominal => crate::grasp::robustness::expand::expand(p, &v),
                    _ => p,
                }))
            })
        }
    };
    checked.map_err(|issue| src.error(issue))
}

/// Which of [`shorthand::LAYOUT_KEYS`] a JSON contact file has at its top level (its syntax is
/// already known to be valid).
fn json_layout(text: &str) -> [bool; 4] {
    serde_json::from_str::<serde_json::Map<String, serde_json::Value>>(text)
        .map(|m| shorthand::LAYOUT_KEYS.map(|k| m.contains_key(k)))
        .unwrap_or([false; 4])
}
