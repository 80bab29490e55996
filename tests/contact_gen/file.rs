//! A generated problem as a problem file (the file contract's `kind = "contact"`, JSON form),
//! so that a case can be solved and inspected with the CLI (`effopt solve CASE.json`), and its
//! known motion beside it. The loader normalizes tangents and motion directions again on read
//! (a change in the last bits), so a solve from the file may take another path than one of
//! the generated problem.

use effopt::contact::{ContactProblem, CostKind, Parameterization};
use serde_json::{json, Value};

use super::Case;

fn points(v: &[nalgebra::Point2<f64>]) -> Value {
    v.iter().map(|p| json!([p.x, p.y])).collect()
}

/// The problem file's text (every float written in full: it reads back exactly).
pub fn problem_json(problem: &ContactProblem) -> String {
    let e = &problem.effector;
    let d = e.dofs;
    let dofs: Vec<&str> = [(d.x, "x"), (d.y, "y"), (d.theta, "theta")]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, n)| *n)
        .collect();
    let mut effector = json!({
        "dofs": dofs,
        "start": e.start.to_array(),
        "fix_start": e.fix_start,
    });
    if let Some(v) = e.max_speed {
        effector["max_speed"] = json!(v);
    }
    if let Some(w) = e.max_turn_rate {
        effector["max_turn_rate"] = json!(w);
    }
    let steps: Vec<Value> = problem
        .steps
        .iter()
        .map(|s| {
            json!({
                "object": points(s.object.vertices()),
                "pose": s.pose.to_array(),
                "h": s.h,
                "contacts": s.contacts.iter().map(|c| json!({
                    "point": [c.point_o.x, c.point_o.y],
                    "tangent": [c.tangent_o.x, c.tangent_o.y],
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let obstacles: Vec<Value> = problem
        .obstacles
        .iter()
        .map(|o| json!({ "polygon": points(o.vertices()) }))
        .collect();
    let cost: Vec<Value> = problem
        .cost
        .iter()
        .map(|t| {
            let mut term = match &t.kind {
                CostKind::Proximity => json!({ "term": "proximity" }),
                CostKind::Motion { direction } => {
                    json!({ "term": "motion", "direction": [direction.x, direction.y] })
                }
                CostKind::PathLength { contacts: None } => json!({ "term": "path_length" }),
                CostKind::PathLength {
                    contacts: Some(list),
                } => json!({ "term": "path_length", "contacts": list }),
                CostKind::Constant => json!({ "term": "constant" }),
            };
            term["weight"] = json!(t.weight);
            term
        })
        .collect();
    let s = &problem.solver;
    let parameterization = match s.parameterization {
        Parameterization::Full => "full",
        Parameterization::Reduced => "reduced",
        Parameterization::Auto => "auto",
    };
    let mut file = json!({
        "kind": "contact",
        "steps": steps,
        "solver": {
            "parameterization": parameterization,
            "max_iterations": s.max_iterations,
            "tolerance": s.tolerance,
        },
    });
    file["effector"] = effector;
    if let Some(name) = &problem.name {
        file["name"] = json!(name);
    }
    if !obstacles.is_empty() {
        file["obstacles"] = json!(obstacles);
    }
    if !cost.is_empty() {
        file["cost"] = json!(cost);
    }
    serde_json::to_string_pretty(&file).expect("plain numbers and strings serialize")
}

/// The known motion: effector poses, path lengths and surfaces, as in `solution.json`.
pub fn known_json(case: &Case) -> String {
    let k = serde_json::to_value(&case.known).expect("plain numbers serialize");
    serde_json::to_string_pretty(&json!({
        "effector": k["effector"],
        "path_length": k["path_length"],
        "surfaces": k["surfaces"],
    }))
    .expect("plain numbers serialize")
}
