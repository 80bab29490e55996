//! `kind = "grasp-quality"` and `kind = "grasp"` files into [`GraspQualityProblem`] and
//! [`GraspProblem`] (thesis Chapter 3).

use super::shape::polygon;
use super::totals::object_vertices;
use super::{at_most, finite, finite_all, int_in, non_negative, positive, Ctx};
use crate::geometry::Pose;
use crate::grasp::problem::{
    AutoContacts, DesignObject, EdgeContact, GraspObject, GraspProblem, GraspQualityProblem,
    GripperCost, Jaw, QualityObject,
};
use crate::io::error::{one_of, FieldPath, Issue};
use crate::io::raw::{
    RawDesignContacts, RawDesignObject, RawEdgeContact, RawGraspFile, RawGraspQualityFile,
    RawPolygon,
};

/// Defaults of the grasp fields that may be left out (the file contract's example values).
const FRICTION: f64 = 0.3;
const PRELOAD: f64 = 1.0;
const COST_WEIGHT: f64 = 1.0;
const RESTARTS: i64 = 20;
const KEEP: i64 = 5;
const SEED: i64 = 1;
/// The initial guess of a design contact's `t` when the file leaves it out: the edge's middle.
const T_GUESS: f64 = 0.5;

const COSTS: [&str; 2] = ["compact", "none"];

/// Validates a grasp-quality file.
pub(crate) fn grasp_quality_problem(
    raw: &RawGraspQualityFile,
    ctx: &mut Ctx<'_>,
) -> Result<GraspQualityProblem, Issue> {
    let root = FieldPath::root();
    let (friction, preload, wrench) = physics(raw.friction, raw.preload, raw.wrench, &root)?;
    let opath = root.key("objects");
    objects_count(raw.objects.len(), &opath, ctx)?;
    object_vertices(raw.objects.iter().map(|o| &o.polygon), ctx.limits)?;
    let objects = raw
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let p = opath.index(i);
            let theta = finite(o.theta.unwrap_or(0.0), &p.key("theta"))?;
            let (object, _) = grasp_object(&o.polygon, &o.contacts, &p, ctx, true, false)?;
            Ok(QualityObject { object, theta })
        })
        .collect::<Result<Vec<_>, Issue>>()?;
    Ok(GraspQualityProblem {
        friction,
        preload,
        wrench,
        free_preload: raw.free_preload.unwrap_or(false),
        objects,
    })
}

/// Validates a grasp design file.
pub(crate) fn grasp_problem(raw: &RawGraspFile, ctx: &mut Ctx<'_>) -> Result<GraspProblem, Issue> {
    let root = FieldPath::root();
    let (friction, preload, wrench) = physics(raw.friction, raw.preload, raw.wrench, &root)?;
    let cost = match raw.cost.as_deref() {
        None | Some("compact") => GripperCost::Compact,
        Some("none") => GripperCost::None,
        Some(other) => {
            return Err(Issue::new(
                &root.key("cost"),
                format!("unknown gripper cost `{other}`"),
                one_of(other, &COSTS),
            ))
        }
    };
    let cost_weight = non_negative(
        raw.cost_weight.unwrap_or(COST_WEIGHT),
        &root.key("cost_weight"),
        "cost weight",
    )?;
    let max_restarts = ctx.limits.max_restarts as i64;
    let restarts = int_in(
        raw.restarts.unwrap_or(RESTARTS),
        1,
        max_restarts,
        &root.key("restarts"),
        "restart count",
    )?;
    let keep = raw.keep.unwrap_or(KEEP.min(restarts));
    if keep > restarts {
        // The bound is the file's own `restarts`, not a fixed range: say so.
        return Err(Issue::new(
            &root.key("keep"),
            format!(
                "keep = {keep} is more than restarts = {restarts}: a run keeps at most one design"
            ),
            format!("keep at most `restarts`, from 1 to {restarts}, or more restarts"),
        ));
    }
    let keep = int_in(
        keep,
        1,
        restarts,
        &root.key("keep"),
        "number of kept designs",
    )?;
    let seed = int_in(
        raw.seed.unwrap_or(SEED),
        0,
        i64::MAX,
        &root.key("seed"),
        "seed",
    )?;
    let opath = root.key("objects");
    objects_count(raw.objects.len(), &opath, ctx)?;
    object_vertices(raw.objects.iter().map(|o| &o.polygon), ctx.limits)?;
    let objects = raw
        .objects
        .iter()
        .enumerate()
        .map(|(i, o)| design_object(o, &opath.index(i), ctx))
        .collect::<Result<Vec<_>, Issue>>()?;
    let problem = GraspProblem {
        name: raw.name.clone(),
        friction,
        preload,
        torque_robust: raw.torque_robust.unwrap_or(false),
        wrench,
        cost,
        cost_weight,
        restarts: restarts as usize,
        keep: keep as usize,
        seed: seed as u64,
        margin: match &raw.robustness {
            Some(r) => crate::grasp::validate::edge_margin(
                r.margin.unwrap_or(0.0),
                &root.key("robustness").key("margin"),
            )?,
            None => 0.0,
        },
        objects,
    };
    // The domain's own invariants (all met by the checks above; kept as the single statement
    // of what a grasp problem must satisfy).
    problem.validate()?;
    Ok(problem)
}

/// The perturbed copies of the `[robustness]` section (`None` when the section or its
/// `variations` is absent): at most `max_objects` objects after the
/// expansion of [`crate::grasp::robustness::expand`]. (Its `margin` is the problem's, read by
/// [`grasp_problem`].)
pub(crate) fn variations(
    raw: &RawGraspFile,
    ctx: &Ctx<'_>,
) -> Result<Option<crate::grasp::robustness::expand::Variations>, Issue> {
    let Some(r) = &raw.robustness else {
        return Ok(None);
    };
    let path = FieldPath::root().key("robustness");
    let k = raw.objects.len().max(1) as i64;
    let max = (ctx.limits.max_objects as i64 / k - 1).max(1);
    let shape = non_negative(
        r.shape.unwrap_or(0.01),
        &path.key("shape"),
        "vertex noise (fraction of the object's size)",
    )?;
    let seed = int_in(
        r.seed.unwrap_or(raw.seed.unwrap_or(SEED)),
        0,
        i64::MAX,
        &path.key("seed"),
        "seed",
    )?;
    let Some(variations) = r.variations else {
        return Ok(None);
    };
    let count = int_in(
        variations,
        1,
        max,
        &path.key("variations"),
        "number of perturbed copies per object (objects times copies plus one at most max_objects)",
    )?;
    Ok(Some(crate::grasp::robustness::expand::Variations {
        count: count as usize,
        shape,
        seed: seed as u64,
    }))
}

fn physics(
    friction: Option<f64>,
    preload: Option<f64>,
    wrench: Option<[f64; 3]>,
    root: &FieldPath,
) -> Result<(f64, f64, [f64; 3]), Issue> {
    let friction = non_negative(
        friction.unwrap_or(FRICTION),
        &root.key("friction"),
        "friction coefficient",
    )?;
    let preload = positive(preload.unwrap_or(PRELOAD), &root.key("preload"), "preload")?;
    let wrench = finite_all(wrench.unwrap_or([0.0; 3]), &root.key("wrench"))?;
    Ok((friction, preload, wrench))
}

/// The object count; the objects' total vertex count (`object_vertices`) is checked right
/// after it, before any object's polygon is validated.
fn objects_count(n: usize, path: &FieldPath, ctx: &Ctx<'_>) -> Result<(), Issue> {
    if n == 0 {
        return Err(Issue::new(
            path,
            "there are no objects",
            "at least one [[objects]] entry with a polygon and contacts",
        ));
    }
    at_most(n, ctx.limits.max_objects, path, "objects", "max_objects")
}

fn design_object(
    raw: &RawDesignObject,
    path: &FieldPath,
    ctx: &mut Ctx<'_>,
) -> Result<DesignObject, Issue> {
    let pose = finite_all(raw.pose.unwrap_or([0.0; 3]), &path.key("pose"))?;
    let cpath = path.key("contacts");
    let (list, auto): (&[RawEdgeContact], _) = match &raw.contacts {
        RawDesignContacts::List(l) => (l, None),
        RawDesignContacts::Auto(s) if s == "auto" => (&[], Some(AutoContacts::DEFAULT)),
        RawDesignContacts::Auto(s) => {
            return Err(Issue::new(
                &cpath,
                format!("unknown contacts `{s}`"),
                "a list of { edge, t, jaw } contacts, \"auto\", or { auto = [n_0, n_1] }",
            ))
        }
        RawDesignContacts::AutoCounts(c) => {
            let max = AutoContacts::MAX_PER_JAW as i64;
            let mut per_jaw = [0; 2];
            for (j, n) in c.auto.iter().enumerate() {
                let p = cpath.key("auto").index(j);
                per_jaw[j] = int_in(*n, 1, max, &p, "per-jaw contact count")? as usize;
            }
            (&[], Some(AutoContacts { per_jaw }))
        }
    };
    let (object, t_given) = grasp_object(&raw.polygon, list, path, ctx, false, auto.is_some())?;
    Ok(DesignObject {
        object,
        pose: Pose::from_array(pose),
        t_given,
        auto,
    })
}

/// The polygon and its edge contacts; `t_required` for grasp-quality (the QP needs the points).
fn grasp_object(
    raw_polygon: &RawPolygon,
    raw_contacts: &[RawEdgeContact],
    path: &FieldPath,
    ctx: &mut Ctx<'_>,
    t_required: bool,
    auto: bool,
) -> Result<(GraspObject, Vec<bool>), Issue> {
    let cpath = path.key("contacts");
    at_most(
        raw_contacts.len(),
        ctx.limits.max_contacts_per_step,
        &cpath,
        "contacts",
        "max_contacts_per_step",
    )?;
    let (polygon, written) = polygon(raw_polygon, &path.key("polygon"), ctx)?;
    let n = written.len() as i64;
    let mut contacts = Vec::with_capacity(raw_contacts.len());
    let mut t_given = Vec::with_capacity(raw_contacts.len());
    let mut on_jaw = [false; 2];
    for (i, c) in raw_contacts.iter().enumerate() {
        let p = cpath.index(i);
        let edge = int_in(c.edge, 0, n - 1, &p.key("edge"), "edge index")? as usize;
        let jaw = match int_in(c.jaw, 0, 1, &p.key("jaw"), "jaw")? {
            0 => Jaw::Zero,
            _ => Jaw::One,
        };
        on_jaw[jaw.index()] = true;
        let t = match c.t {
            Some(t) if (0.0..=1.0).contains(&t) => t,
            Some(t) => {
                return Err(Issue::new(
                    &p.key("t"),
                    format!("t = {t} is outside the edge"),
                    "a position along the edge t in [0, 1] (0 at vertex `edge`, 1 at the next)",
                ))
            }
            None if t_required => {
                return Err(Issue::new(
                    &p.key("t"),
                    "the required field `t` is missing",
                    "the contact's position along its edge, t in [0, 1]",
                ))
            }
            None => T_GUESS,
        };
        t_given.push(c.t.is_some());
        contacts.push(EdgeContact { edge, t, jaw });
    }
    for (j, has) in on_jaw.iter().enumerate() {
        if !has && !auto {
            return Err(Issue::new(
                &cpath,
                format!("no contact is on jaw {j}"),
                "contacts on both jaws (jaw = 0 and jaw = 1) for every object: a parallel-jaw \
                 grasp needs both",
            ));
        }
    }
    Ok((
        GraspObject {
            polygon,
            vertices_as_written: written,
            contacts,
        },
        t_given,
    ))
}
