//! What every problem must satisfy, whether read from a file ([`crate::io`]) or built in code:
//! the error of a validation ([`ProblemError`]: the field's path, what is wrong, what was
//! expected) and the checks that [`crate::contact::ContactProblem::validate`] and
//! [`crate::grasp::problem::GraspProblem::validate`] share with the file loader, so that a
//! problem built in code is refused with the loader's own words.

use std::fmt;

use thiserror::Error;

/// One step of a [`FieldPath`]: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table (TOML) or object (JSON).
    Key(String),
    /// An index into an array, from 0.
    Index(usize),
}

/// The path of a field inside a problem file, displayed as `steps[3].contacts[1].tangent`.
///
/// The empty path is the top level of the file and displays as `(top level)`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FieldPath(pub Vec<Segment>);

impl FieldPath {
    /// The top level of the file.
    pub fn root() -> Self {
        Self(Vec::new())
    }

    /// This path extended by a table key.
    pub fn key(&self, key: &str) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Key(key.to_owned()));
        Self(v)
    }

    /// This path extended by an array index.
    pub fn index(&self, i: usize) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Index(i));
        Self(v)
    }

    /// The segments, outermost first.
    pub fn segments(&self) -> &[Segment] {
        &self.0
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return f.write_str("(top level)");
        }
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) => {
                    if i > 0 {
                        f.write_str(".")?;
                    }
                    f.write_str(k)?;
                }
                Segment::Index(j) => write!(f, "[{j}]")?,
            }
        }
        Ok(())
    }
}

/// A problem that violates an invariant of its type (thesis Sec. 2.1.1 for contact
/// problems, Secs. 3.1-3.4 for grasp problems). Its `Display` text is the file loader's
/// message without the file name and location: `field: what is wrong; expected what`.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {problem}; expected {expected}")]
pub struct ProblemError {
    /// The offending field's path, as a problem file would spell it.
    pub field: FieldPath,
    /// What is wrong.
    pub problem: String,
    /// What would be accepted.
    pub expected: String,
}

impl ProblemError {
    /// An error about `field`.
    pub fn new(field: &FieldPath, problem: impl Into<String>, expected: impl Into<String>) -> Self {
        Self {
            field: field.clone(),
            problem: problem.into(),
            expected: expected.into(),
        }
    }
}

/// A non-negative finite number (weights, friction, rate limits).
pub(crate) fn non_negative(v: f64, path: &FieldPath, what: &str) -> Result<f64, ProblemError> {
    if v >= 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(ProblemError::new(
            path,
            format!("{what} is {v}"),
            format!("a {what} >= 0"),
        ))
    }
}

/// A strictly positive finite number (h, preload, tolerance).
pub(crate) fn positive(v: f64, path: &FieldPath, what: &str) -> Result<f64, ProblemError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(ProblemError::new(
            path,
            format!("{what} is {v}"),
            format!("a {what} > 0"),
        ))
    }
}

/// A finite number.
pub(crate) fn finite(v: f64, path: &FieldPath) -> Result<f64, ProblemError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ProblemError::new(
            path,
            "the number is NaN or infinite",
            "a finite number",
        ))
    }
}

/// Every entry finite (the path of the first that is not gets its index).
pub(crate) fn finite_all<const N: usize>(
    v: [f64; N],
    path: &FieldPath,
) -> Result<[f64; N], ProblemError> {
    for (i, x) in v.iter().enumerate() {
        finite(*x, &path.index(i))?;
    }
    Ok(v)
}

/// An integer in `lo..=hi`.
pub(crate) fn int_in(
    v: i64,
    lo: i64,
    hi: i64,
    path: &FieldPath,
    what: &str,
) -> Result<i64, ProblemError> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(ProblemError::new(
            path,
            format!("{what} {v} is out of range"),
            format!("an integer {what} from {lo} to {hi}"),
        ))
    }
}

/// A count in `lo..=hi` (as [`int_in`], for sizes held as `usize`).
pub(crate) fn count_in(
    v: usize,
    lo: usize,
    hi: usize,
    path: &FieldPath,
    what: &str,
) -> Result<usize, ProblemError> {
    let clamp = |x: usize| i64::try_from(x).unwrap_or(i64::MAX);
    int_in(clamp(v), clamp(lo), clamp(hi), path, what).map(|_| v)
}

/// The error for a number that is not finite (`finite == false`) or above
/// [`crate::io::MAX_MAGNITUDE`] (the file loader's words for such a number anywhere in a file).
pub(crate) fn out_of_range(path: &FieldPath, finite: bool) -> ProblemError {
    let max = crate::io::MAX_MAGNITUDE;
    if finite {
        ProblemError::new(
            path,
            format!("the number's magnitude is above {max:e}, where squares and sums of coordinates overflow"),
            format!("a number between -{max:e} and {max:e} (units are arbitrary: rescale the problem)"),
        )
    } else {
        ProblemError::new(
            path,
            "the number is NaN or infinite",
            "a finite number (TOML's nan and inf are not accepted)",
        )
    }
}

/// Every entry a number a problem file may hold: finite, magnitude at most
/// [`crate::io::MAX_MAGNITUDE`] (the path of the first that is not gets its index).
pub(crate) fn numbers<const N: usize>(v: [f64; N], path: &FieldPath) -> Result<(), ProblemError> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(out_of_range(&path.index(i), false));
        }
        if x.abs() > crate::io::MAX_MAGNITUDE {
            return Err(out_of_range(&path.index(i), true));
        }
    }
    Ok(())
}
