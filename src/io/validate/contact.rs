//! `kind = "contact"` files into [`ContactProblem`] (thesis Sec. 2.1.1).

use nalgebra::Point2;
use std::sync::Arc;

use super::contacts::{contact, Object};
use super::shape::{polygon, unit};
use super::totals::contact_vertices;
use super::{at_most, finite_all, int_in, non_negative, positive, Ctx};
use crate::contact::{
    ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, Parameterization, SolverSpec, Step,
};
use crate::geometry::{Polygon, Pose};
use crate::io::error::{closest, one_of, FieldPath, Issue};
use crate::io::raw::{RawContactFile, RawCost, RawEffector, RawPolygon, RawSolver, RawStep};
use crate::io::shorthand::{steps_of, Layout};

const DOFS: [&str; 3] = ["x", "y", "theta"];
const TERMS: [&str; 4] = ["proximity", "motion", "path_length", "constant"];
const PARAMETERIZATIONS: [&str; 3] = ["full", "reduced", "auto"];

/// Validates a contact-trajectory file (its `[[steps]]`, or the motion shorthand expanded).
pub(crate) fn contact_problem(
    raw: &RawContactFile,
    ctx: &mut Ctx<'_>,
) -> Result<ContactProblem, Issue> {
    let root = FieldPath::root();
    let effector = effector(&raw.effector, &root.key("effector"), ctx)?;
    let (raw_steps, layout) = steps_of(raw, ctx.limits)?;
    let n_c = step_counts(&raw_steps, layout, ctx)?;
    let obstacles_path = root.key("obstacles");
    at_most(
        raw.obstacles.len(),
        ctx.limits.max_obstacles,
        &obstacles_path,
        "obstacles",
        "max_obstacles",
    )?;
    // All list sizes are bounded now; the total vertex count comes before any polygon is
    // validated (each costs time quadratic in its vertex count).
    contact_vertices(&raw_steps, layout, &raw.obstacles, ctx.limits)?;

    let steps = steps(&raw_steps, layout, n_c, ctx)?;
    let obstacles = raw
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| {
            polygon(&o.polygon, &obstacles_path.index(i).key("polygon"), ctx).map(|(p, _)| p)
        })
        .collect::<Result<Vec<_>, _>>()?;

    let cost_path = root.key("cost");
    at_most(
        raw.cost.len(),
        ctx.limits.max_cost_terms,
        &cost_path,
        "cost terms",
        "max_cost_terms",
    )?;
    let cost = raw
        .cost
        .iter()
        .enumerate()
        .map(|(i, c)| cost_term(c, &cost_path.index(i), n_c))
        .collect::<Result<Vec<_>, _>>()?;

    let solver = match &raw.solver {
        Some(s) => solver(s, &root.key("solver"), ctx, steps.len(), n_c, &effector)?,
        None => SolverSpec::default(),
    };
    let problem = ContactProblem {
        name: raw.name.clone(),
        effector,
        steps,
        obstacles,
        cost,
        solver,
    };
    // The domain's own invariants, with the same limits and tolerances (all met by the checks
    // above, which name a shorthand file's own fields; kept as the single statement of what a
    // contact problem must satisfy).
    problem.validate_with(ctx.limits, ctx.tol)?;
    Ok(problem)
}

fn effector(raw: &RawEffector, path: &FieldPath, _ctx: &Ctx<'_>) -> Result<EffectorSpec, Issue> {
    let dpath = path.key("dofs");
    let mut dofs = DofSet::default();
    if raw.dofs.is_empty() {
        return Err(Issue::new(
            &dpath,
            "the DOF list is empty",
            "a non-empty subset of \"x\", \"y\", \"theta\"",
        ));
    }
    for (i, d) in raw.dofs.iter().enumerate() {
        let slot = match d.as_str() {
            "x" => &mut dofs.x,
            "y" => &mut dofs.y,
            "theta" => &mut dofs.theta,
            other => {
                // The guess is among the DOFs not listed yet (`["x", "z"]` means `y`).
                let unused: Vec<&str> = DOFS
                    .into_iter()
                    .filter(|k| !raw.dofs.iter().any(|d| d == k))
                    .collect();
                let list = "one of `x`, `y`, `theta`";
                let expected = match closest(other, &unused) {
                    Some(k) => format!("{list} (did you mean `{k}`?)"),
                    None => list.to_owned(),
                };
                return Err(Issue::new(
                    &dpath.index(i),
                    format!("unknown DOF `{other}`"),
                    expected,
                ));
            }
        };
        if *slot {
            return Err(Issue::new(
                &dpath.index(i),
                format!("the DOF `{d}` is listed twice"),
                "each of \"x\", \"y\", \"theta\" at most once",
            ));
        }
        *slot = true;
    }
    let start = finite_all(raw.start.unwrap_or([0.0; 3]), &path.key("start"))?;
    let rate = |v: Option<f64>, key: &str, what: &str| {
        v.map(|v| non_negative(v, &path.key(key), what)).transpose()
    };
    Ok(EffectorSpec {
        dofs,
        start: Pose::from_array(start),
        fix_start: raw.fix_start.unwrap_or(true),
        max_speed: rate(raw.max_speed, "max_speed", "speed limit")?,
        max_turn_rate: rate(raw.max_turn_rate, "max_turn_rate", "turn-rate limit")?,
    })
}

/// The step and contact counts, checked before any step is validated; returns `N_c`.
fn step_counts(raw: &[RawStep], layout: Layout, ctx: &Ctx<'_>) -> Result<usize, Issue> {
    let path = &layout.steps();
    if raw.len() < 2 {
        return Err(Issue::new(
            path,
            format!(
                "{} step{} given, so N_t = {} (at least one interval is needed)",
                raw.len(),
                if raw.len() == 1 { "" } else { "s" },
                raw.len().saturating_sub(1)
            ),
            "at least 2 [[steps]] (k = 0..N_t with N_t >= 1)",
        ));
    }
    at_most(raw.len(), ctx.limits.max_steps, path, "steps", "max_steps")?;
    // The contact count is bounded and uniform before any contact is validated.
    let n_c = raw[0].contacts.len();
    for (k, s) in raw.iter().enumerate() {
        let cpath = layout.contacts(k);
        if s.contacts.is_empty() {
            return Err(Issue::new(
                &cpath,
                "the step has no contacts",
                "at least one { point = [x, y], tangent = [dx, dy] } per step (N_c >= 1)",
            ));
        }
        at_most(
            s.contacts.len(),
            ctx.limits.max_contacts_per_step,
            &cpath,
            "contacts",
            "max_contacts_per_step",
        )?;
        if s.contacts.len() != n_c {
            return Err(Issue::new(
                &cpath,
                format!(
                    "step {k} has {} contacts but step 0 has {n_c}",
                    s.contacts.len()
                ),
                format!("the same number of contacts N_c = {n_c} at every step"),
            ));
        }
    }
    let total = n_c * raw.len();
    if total > ctx.limits.max_total_contacts {
        return Err(Issue::new(
            path,
            format!("{total} contacts over all steps"),
            format!(
                "at most {} contacts in all (Limits::max_total_contacts)",
                ctx.limits.max_total_contacts
            ),
        ));
    }
    Ok(n_c)
}

/// The steps, after [`step_counts`] and the total vertex count.
fn steps(
    raw: &[RawStep],
    layout: Layout,
    n_c: usize,
    ctx: &mut Ctx<'_>,
) -> Result<Vec<Step>, Issue> {
    let mut out: Vec<Step> = Vec::with_capacity(raw.len());
    // The last object given: as written, validated, and its vertices as written.
    type Shared<'r> = (&'r RawPolygon, Arc<Polygon>, Arc<Vec<Point2<f64>>>);
    let mut previous: Option<Shared<'_>> = None;
    let mut checks = 0usize;
    for (k, s) in raw.iter().enumerate() {
        let object = match (&s.object, &previous) {
            (None, Some((_, p, w))) => (p.clone(), w.clone()),
            (None, None) => {
                return Err(Issue::new(
                    &layout.object(k),
                    "step 0 has no object",
                    "an object polygon at step 0 (later steps may leave it out to repeat \
                     the previous one)",
                ))
            }
            // The same polygon as the previous step's: share it (and validate it once).
            (Some(r), Some((pr, p, w))) if *pr == r => (p.clone(), w.clone()),
            (Some(r), _) => {
                let (p, w) = polygon(r, &layout.object(k), ctx)?;
                (Arc::new(p), Arc::new(w))
            }
        };
        if let Some(r) = &s.object {
            previous = Some((r, object.0.clone(), object.1.clone()));
        }
        let (object, written) = object;
        let pose = finite_all(s.pose, &layout.pose(k))?;
        let h = positive(s.h.unwrap_or(1.0), &layout.h(k), "time step h")?;
        checks += n_c * object.len();
        if checks > ctx.limits.max_contact_checks {
            return Err(Issue::new(
                &layout.step(k),
                format!(
                    "checking the contacts of steps 0..={k} against their objects' edges takes \
                     more than {} point-edge tests",
                    ctx.limits.max_contact_checks
                ),
                "fewer steps or contacts, or objects with fewer vertices \
                 (Limits::max_contact_checks)",
            ));
        }
        let mut contacts = Vec::with_capacity(n_c);
        let name = layout.object_name(k);
        let on = Object {
            polygon: &object,
            written: &written,
            name: &name,
        };
        for (i, c) in s.contacts.iter().enumerate() {
            contacts.push(contact(c, &on, ctx.tol, &layout.contact(k, i))?);
        }
        out.push(Step {
            object,
            pose: Pose::from_array(pose),
            h,
            contacts,
        });
    }
    Ok(out)
}

fn cost_term(raw: &RawCost, path: &FieldPath, n_c: usize) -> Result<CostTerm, Issue> {
    let weight = non_negative(raw.weight.unwrap_or(1.0), &path.key("weight"), "weight")?;
    let tpath = path.key("term");
    let not_for = |field: &str, term: &str| {
        Issue::new(
            &path.key(field),
            format!("`{field}` does not apply to the term `{term}`"),
            "`direction` only with term = \"motion\", `contacts` only with term = \
             \"path_length\"",
        )
    };
    let kind = match raw.term.as_str() {
        "proximity" | "constant" => {
            if raw.direction.is_some() {
                return Err(not_for("direction", &raw.term));
            }
            if raw.contacts.is_some() {
                return Err(not_for("contacts", &raw.term));
            }
            if raw.term == "proximity" {
                CostKind::Proximity
            } else {
                CostKind::Constant
            }
        }
        "motion" => {
            if raw.contacts.is_some() {
                return Err(not_for("contacts", "motion"));
            }
            let dpath = path.key("direction");
            let Some(d) = raw.direction else {
                return Err(Issue::new(
                    &dpath,
                    "the motion term needs a `direction`",
                    "direction = [dx, dy], the world direction whose motion is penalized",
                ));
            };
            let d = finite_all(d, &dpath)?;
            let Some(direction) = unit(d) else {
                return Err(Issue::new(
                    &dpath,
                    "the direction has zero length",
                    "a non-zero direction [dx, dy] (it is normalized on read)",
                ));
            };
            CostKind::Motion { direction }
        }
        "path_length" => {
            if raw.direction.is_some() {
                return Err(not_for("direction", "path_length"));
            }
            let contacts = match &raw.contacts {
                None => None,
                Some(list) => {
                    let cpath = path.key("contacts");
                    if list.is_empty() {
                        return Err(Issue::new(
                            &cpath,
                            "the contact list is empty",
                            "contact indices from 0 to N_c - 1, or leave `contacts` out for all",
                        ));
                    }
                    let mut seen = vec![false; n_c];
                    let mut out = Vec::with_capacity(list.len());
                    for (j, &c) in list.iter().enumerate() {
                        let c = int_in(c, 0, n_c as i64 - 1, &cpath.index(j), "contact index")?
                            as usize;
                        if std::mem::replace(&mut seen[c], true) {
                            return Err(Issue::new(
                                &cpath.index(j),
                                format!("contact {c} is listed twice"),
                                "each contact index at most once",
                            ));
                        }
                        out.push(c);
                    }
                    Some(out)
                }
            };
            CostKind::PathLength { contacts }
        }
        other => {
            return Err(Issue::new(
                &tpath,
                format!("unknown cost term `{other}`"),
                one_of(other, &TERMS),
            ))
        }
    };
    Ok(CostTerm { weight, kind })
}

fn solver(
    raw: &RawSolver,
    path: &FieldPath,
    ctx: &Ctx<'_>,
    n_steps: usize,
    n_c: usize,
    effector: &EffectorSpec,
) -> Result<SolverSpec, Issue> {
    let d = SolverSpec::default();
    let ppath = path.key("parameterization");
    let parameterization = match raw.parameterization.as_deref() {
        None | Some("auto") => Parameterization::Auto,
        Some("full") => Parameterization::Full,
        Some("reduced") => {
            let n_d = effector.dofs.count();
            if n_c >= n_d {
                return Err(Issue::new(
                    &ppath,
                    format!(
                        "the reduced parameterization needs fewer contacts than DOFs, but \
                         N_c = {n_c} and N_d = {n_d}"
                    ),
                    "\"full\" or \"auto\" (reduced keeps N_d - N_c > 0 free variables per step, \
                     thesis Sec. 2.4)",
                ));
            }
            Parameterization::Reduced
        }
        Some(other) => {
            return Err(Issue::new(
                &ppath,
                format!("unknown parameterization `{other}`"),
                one_of(other, &PARAMETERIZATIONS),
            ))
        }
    };
    let max_iterations = match raw.max_iterations {
        None => d.max_iterations,
        Some(m) => int_in(
            m,
            1,
            ctx.limits.max_iterations as i64,
            &path.key("max_iterations"),
            "iteration limit",
        )? as usize,
    };
    let tolerance = positive(
        raw.tolerance.unwrap_or(d.tolerance),
        &path.key("tolerance"),
        "tolerance",
    )?;
    let initial_guess = match &raw.initial_guess {
        None => None,
        Some(g) => {
            let gpath = path.key("initial_guess");
            if g.len() != n_steps {
                return Err(Issue::new(
                    &gpath,
                    format!("{} poses given for {n_steps} steps", g.len()),
                    format!("N_t + 1 = {n_steps} effector poses [x, y, theta], one per step"),
                ));
            }
            Some(
                g.iter()
                    .enumerate()
                    .map(|(k, p)| finite_all(*p, &gpath.index(k)).map(Pose::from_array))
                    .collect::<Result<Vec<_>, _>>()?,
            )
        }
    };
    let smoothing = match raw.smoothing {
        None => None,
        Some(r) => Some(positive(r, &path.key("smoothing"), "smoothing radius")?),
    };
    Ok(SolverSpec {
        parameterization,
        max_iterations,
        tolerance,
        initial_guess,
        smoothing,
    })
}
