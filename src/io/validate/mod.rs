//! Validation: raw file types into the typed problems, with one [`Issue`] (a field path, what
//! is wrong, what was expected) for the first problem found.
//!
//! Sizes are checked against [`Limits`] before anything that grows with them is built.

mod contact;
mod contacts;
mod grasp;
mod shape;
mod totals;

pub(crate) use contact::contact_problem;
pub(crate) use grasp::{grasp_problem, grasp_quality_problem, variations};

use super::error::{FieldPath, Issue};
use super::{Limits, Tolerances};

/// What validation carries along: the settings and the running totals the limits bound.
pub(crate) struct Ctx<'a> {
    pub(crate) limits: &'a Limits,
    pub(crate) tol: &'a Tolerances,
    /// Vertices of the distinct polygons validated so far.
    pub(crate) total_vertices: usize,
}

impl<'a> Ctx<'a> {
    pub(crate) fn new(limits: &'a Limits, tol: &'a Tolerances) -> Self {
        Self {
            limits,
            tol,
            total_vertices: 0,
        }
    }
}

/// Refuses a list longer than `limit` (checked before its items are validated or built).
fn at_most(
    len: usize,
    limit: usize,
    path: &FieldPath,
    what: &str,
    knob: &str,
) -> Result<(), Issue> {
    if len > limit {
        Err(Issue::new(
            path,
            format!("{len} {what}, more than the limit of {limit}"),
            format!("at most {limit} {what} (Limits::{knob})"),
        ))
    } else {
        Ok(())
    }
}

/// A non-negative finite number (weights, friction, rate limits).
fn non_negative(v: f64, path: &FieldPath, what: &str) -> Result<f64, Issue> {
    if v >= 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Issue::new(
            path,
            format!("{what} is {v}"),
            format!("a {what} >= 0"),
        ))
    }
}

/// A strictly positive finite number (h, preload, tolerance).
fn positive(v: f64, path: &FieldPath, what: &str) -> Result<f64, Issue> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(Issue::new(
            path,
            format!("{what} is {v}"),
            format!("a {what} > 0"),
        ))
    }
}

/// A finite number (numbers are checked anywhere for NaN/inf by the front end; this guards the
/// fields computed from them too).
fn finite(v: f64, path: &FieldPath) -> Result<f64, Issue> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Issue::new(
            path,
            "the number is NaN or infinite",
            "a finite number",
        ))
    }
}

fn finite_all<const N: usize>(v: [f64; N], path: &FieldPath) -> Result<[f64; N], Issue> {
    for (i, x) in v.iter().enumerate() {
        finite(*x, &path.index(i))?;
    }
    Ok(v)
}

/// An integer in `lo..=hi`.
fn int_in(v: i64, lo: i64, hi: i64, path: &FieldPath, what: &str) -> Result<i64, Issue> {
    if (lo..=hi).contains(&v) {
        Ok(v)
    } else {
        Err(Issue::new(
            path,
            format!("{what} {v} is out of range"),
            format!("an integer {what} from {lo} to {hi}"),
        ))
    }
}
