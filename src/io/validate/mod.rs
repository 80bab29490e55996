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

pub(crate) use crate::problem::{finite, finite_all, int_in, non_negative, positive};
