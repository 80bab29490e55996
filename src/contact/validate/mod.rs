//! The invariants of a contact-trajectory problem (thesis Sec. 2.1.1 and Problem (2.3)),
//! checked on the typed problem with the file loader's messages:
//! [`ContactProblem::validate`]. [`crate::contact::solve`] refuses a problem that fails them.

mod boundary;

pub(crate) use boundary::check_contact;

use nalgebra::{Point2, Vector2};

use crate::contact::{ContactProblem, CostKind, CostTerm, Parameterization, SolverSpec};
use crate::geometry::Polygon;
use crate::io::{Limits, Tolerances};
use crate::problem::{count_in, non_negative, numbers, positive, FieldPath, ProblemError};

/// How far from 1 the length of a tangent or a motion direction may be (the loader
/// normalizes them; a problem built in code must give unit vectors).
const UNIT_TOLERANCE: f64 = 1e-9;

impl ContactProblem {
    /// [`ContactProblem::validate_with`] with the file loader's default limits and tolerances.
    ///
    /// # Errors
    /// The first violated invariant, as [`ProblemError`].
    pub fn validate(&self) -> Result<(), ProblemError> {
        self.validate_with(&Limits::default(), &Tolerances::default())
    }

    /// Checks every invariant the solver relies on, in the order and with the message of the
    /// file loader (fields are named as in a file's `[[steps]]`): the effector has DOFs, a
    /// finite start and non-negative rate limits; at least 2 steps, each with the same
    /// non-zero number of contacts, a finite pose and `h > 0`; every contact point finite and
    /// on its object's boundary, every tangent a unit vector along the boundary there
    /// (Sec. 2.1.1, within `tol`); cost weights `>= 0`, motion directions unit, path-length
    /// contact lists non-empty, in range and without repeats; a reduced parameterization only
    /// with `N_c < N_d`; `1 <= max_iterations <= limits.max_iterations`, `tolerance > 0`, an
    /// initial guess of `N_t + 1` finite poses, a smoothing radius `> 0`. (The loader's size
    /// limits beyond these are about files, not problems.)
    ///
    /// # Errors
    /// The first violated invariant, as [`ProblemError`].
    pub fn validate_with(&self, limits: &Limits, tol: &Tolerances) -> Result<(), ProblemError> {
        let root = FieldPath::root();
        let epath = root.key("effector");
        let e = &self.effector;
        if e.dofs.count() == 0 {
            return Err(ProblemError::new(
                &epath.key("dofs"),
                "the DOF list is empty",
                "a non-empty subset of \"x\", \"y\", \"theta\"",
            ));
        }
        numbers(e.start.to_array(), &epath.key("start"))?;
        if let Some(v) = e.max_speed {
            non_negative(v, &epath.key("max_speed"), "speed limit")?;
        }
        if let Some(v) = e.max_turn_rate {
            non_negative(v, &epath.key("max_turn_rate"), "turn-rate limit")?;
        }
        let n_c = step_counts(self, &root.key("steps"))?;
        for (k, s) in self.steps.iter().enumerate() {
            let spath = root.key("steps").index(k);
            numbers(s.pose.to_array(), &spath.key("pose"))?;
            positive(s.h, &spath.key("h"), "time step h")?;
            let written = written_order(&s.object);
            let name = format!("steps[{k}].object");
            for (i, c) in s.contacts.iter().enumerate() {
                let cpath = spath.key("contacts").index(i);
                let (ppath, tpath) = (cpath.key("point"), cpath.key("tangent"));
                numbers([c.point_o.x, c.point_o.y], &ppath)?;
                numbers([c.tangent_o.x, c.tangent_o.y], &tpath)?;
                unit(&c.tangent_o, &tpath, "tangent")?;
                check_contact(
                    &s.object,
                    &written,
                    &c.point_o,
                    &c.tangent_o,
                    tol,
                    &ppath,
                    &tpath,
                    &name,
                )?;
            }
        }
        for (i, c) in self.cost.iter().enumerate() {
            cost_term(c, &root.key("cost").index(i), n_c)?;
        }
        solver(self, &self.solver, &root.key("solver"), limits, n_c)
    }
}

/// The vertices in the order they were given to [`Polygon::new`] (the order a file's edge and
/// vertex indices refer to).
fn written_order(p: &Polygon) -> Vec<Point2<f64>> {
    let mut v = p.vertices().to_vec();
    if p.was_reversed() {
        v.reverse();
    }
    v
}

/// A unit vector, as the loader makes it (zero length: the loader's own message).
fn unit(v: &Vector2<f64>, path: &FieldPath, what: &str) -> Result<(), ProblemError> {
    let n = v.norm();
    if n == 0.0 {
        return Err(ProblemError::new(
            path,
            format!("the {what} has zero length"),
            "a non-zero direction [dx, dy] (it is normalized on read)",
        ));
    }
    if (n - 1.0).abs() > UNIT_TOLERANCE {
        return Err(ProblemError::new(
            path,
            format!("the {what} [{}, {}] has length {n}, not 1", v.x, v.y),
            format!("a unit {what} (a problem file's is normalized on read)"),
        ));
    }
    Ok(())
}

/// The step and contact counts; returns `N_c`.
fn step_counts(problem: &ContactProblem, path: &FieldPath) -> Result<usize, ProblemError> {
    let n = problem.steps.len();
    if n < 2 {
        return Err(ProblemError::new(
            path,
            format!(
                "{n} step{} given, so N_t = {} (at least one interval is needed)",
                if n == 1 { "" } else { "s" },
                n.saturating_sub(1)
            ),
            "at least 2 [[steps]] (k = 0..N_t with N_t >= 1)",
        ));
    }
    let n_c = problem.steps[0].contacts.len();
    for (k, s) in problem.steps.iter().enumerate() {
        let cpath = path.index(k).key("contacts");
        if s.contacts.is_empty() {
            return Err(ProblemError::new(
                &cpath,
                "the step has no contacts",
                "at least one { point = [x, y], tangent = [dx, dy] } per step (N_c >= 1)",
            ));
        }
        if s.contacts.len() != n_c {
            return Err(ProblemError::new(
                &cpath,
                format!(
                    "step {k} has {} contacts but step 0 has {n_c}",
                    s.contacts.len()
                ),
                format!("the same number of contacts N_c = {n_c} at every step"),
            ));
        }
    }
    Ok(n_c)
}

fn cost_term(c: &CostTerm, path: &FieldPath, n_c: usize) -> Result<(), ProblemError> {
    non_negative(c.weight, &path.key("weight"), "weight")?;
    match &c.kind {
        CostKind::Motion { direction } => {
            let dpath = path.key("direction");
            numbers([direction.x, direction.y], &dpath)?;
            unit(direction, &dpath, "direction")
        }
        CostKind::PathLength {
            contacts: Some(list),
        } => {
            let cpath = path.key("contacts");
            if list.is_empty() {
                return Err(ProblemError::new(
                    &cpath,
                    "the contact list is empty",
                    "contact indices from 0 to N_c - 1, or leave `contacts` out for all",
                ));
            }
            let mut seen = vec![false; n_c];
            for (j, &c) in list.iter().enumerate() {
                count_in(c, 0, n_c - 1, &cpath.index(j), "contact index")?;
                if std::mem::replace(&mut seen[c], true) {
                    return Err(ProblemError::new(
                        &cpath.index(j),
                        format!("contact {c} is listed twice"),
                        "each contact index at most once",
                    ));
                }
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

fn solver(
    problem: &ContactProblem,
    s: &SolverSpec,
    path: &FieldPath,
    limits: &Limits,
    n_c: usize,
) -> Result<(), ProblemError> {
    let n_d = problem.effector.dofs.count();
    if s.parameterization == Parameterization::Reduced && n_c >= n_d {
        return Err(ProblemError::new(
            &path.key("parameterization"),
            format!(
                "the reduced parameterization needs fewer contacts than DOFs, but N_c = {n_c} \
                 and N_d = {n_d}"
            ),
            "\"full\" or \"auto\" (reduced keeps N_d - N_c > 0 free variables per step, \
             thesis Sec. 2.4)",
        ));
    }
    count_in(
        s.max_iterations,
        1,
        limits.max_iterations,
        &path.key("max_iterations"),
        "iteration limit",
    )?;
    positive(s.tolerance, &path.key("tolerance"), "tolerance")?;
    if let Some(g) = &s.initial_guess {
        let gpath = path.key("initial_guess");
        let n_steps = problem.steps.len();
        if g.len() != n_steps {
            return Err(ProblemError::new(
                &gpath,
                format!("{} poses given for {n_steps} steps", g.len()),
                format!("N_t + 1 = {n_steps} effector poses [x, y, theta], one per step"),
            ));
        }
        for (k, p) in g.iter().enumerate() {
            numbers(p.to_array(), &gpath.index(k))?;
        }
    }
    if let Some(r) = s.smoothing {
        positive(r, &path.key("smoothing"), "smoothing radius")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
