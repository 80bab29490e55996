//! Problem-file loading, part 1: valid files of every kind (TOML and JSON giving equal typed
//! problems, defaults), syntax, `kind` and structural errors. Parts 2 and 3: tests/io_values.rs
//! (numbers, polygons, names, indices, the Sec. 2.1.1 checks) and tests/io_limits.rs (limits,
//! no-panic property tests, the example problems).

mod io_common;

use effopt::contact::{CostKind, Parameterization};
use effopt::grasp::problem::{GripperCost, Jaw};
use effopt::io::{load_problem, LoadError, Problem};
use io_common::*;
use std::sync::Arc;

// ---- valid files -------------------------------------------------------------------------

#[test]
fn contact_toml_and_json_give_the_same_problem() {
    let a = toml(CONTACT_TOML).unwrap();
    let b = json(CONTACT_JSON).unwrap();
    assert_eq!(a, b);
    let c = contact(a);
    assert_eq!(c.name.as_deref(), Some("square slide"));
    assert_eq!(c.steps.len(), 3);
    assert_eq!(c.effector.dofs.count(), 2);
    assert!(c.effector.dofs.x && c.effector.dofs.theta && !c.effector.dofs.y);
    assert_eq!(c.effector.max_speed, Some(1.0));
    // Tangents are normalized on read; h defaults to 1.
    assert_eq!(
        c.steps[0].contacts[0].tangent_o,
        nalgebra::Vector2::new(0.0, 1.0)
    );
    let t = c.steps[2].contacts[0].tangent_o;
    assert!((t.norm() - 1.0).abs() < 1e-15 && t.x > 0.0 && t.y < 0.0);
    assert_eq!((c.steps[0].h, c.steps[1].h, c.steps[2].h), (1.0, 0.5, 1.0));
    // A left-out object and a repeated one share the first step's polygon.
    assert!(Arc::ptr_eq(&c.steps[0].object, &c.steps[1].object));
    assert!(Arc::ptr_eq(&c.steps[0].object, &c.steps[2].object));
    assert_eq!(c.obstacles.len(), 1);
    assert_eq!(c.cost.len(), 4);
    assert_eq!(c.cost[1].weight, 0.5);
    assert_eq!(
        c.cost[1].kind,
        CostKind::Motion {
            direction: nalgebra::Vector2::new(0.0, 1.0)
        }
    );
    assert_eq!(
        c.cost[2].kind,
        CostKind::PathLength {
            contacts: Some(vec![0])
        }
    );
    assert_eq!(c.solver.parameterization, Parameterization::Reduced);
    assert_eq!(c.solver.max_iterations, 100);
    assert_eq!(c.solver.initial_guess.as_ref().unwrap()[2].theta, 0.2);
}

#[test]
fn contact_defaults_follow_the_contract() {
    let text = r#"kind = "contact"
[effector]
dofs = ["theta"]
[[steps]]
object = { regular = 4, radius = 1.0 }
pose = [0, 0, 0]
contacts = [ { point = [1.0, 0.0], tangent = [1.0, 1.0] } ]
[[steps]]
pose = [0, 0, 0.1]
contacts = [ { point = [1.0, 0.0], tangent = [1.0, 1.0] } ]
"#;
    let c = contact(toml(text).unwrap());
    assert_eq!(c.effector.start, effopt::geometry::Pose::identity());
    assert!(c.effector.fix_start);
    assert_eq!(
        (c.effector.max_speed, c.effector.max_turn_rate),
        (None, None)
    );
    assert_eq!(c.steps[1].h, 1.0);
    assert!(c.cost.is_empty() && c.obstacles.is_empty() && c.name.is_none());
    assert_eq!(c.solver, effopt::contact::SolverSpec::default());
    assert_eq!(c.solver.max_iterations, 3000);
    assert_eq!(c.solver.tolerance, 1e-8);
    assert_eq!(c.steps[0].object.len(), 4);
}

#[test]
fn grasp_quality_toml_and_json_give_the_same_problem() {
    let a = toml(QUALITY_TOML).unwrap();
    assert_eq!(a, json(QUALITY_JSON).unwrap());
    let Problem::GraspQuality(q) = a else {
        panic!()
    };
    assert_eq!((q.friction, q.preload, q.free_preload), (0.3, 1.0, false));
    let o = &q.objects[0].object;
    assert_eq!(o.contacts[0].jaw, Jaw::Zero);
    assert_eq!(
        o.contact_point(o.contacts[0].edge, 0.5),
        nalgebra::Point2::new(-1.0, 0.0)
    );
    assert_eq!(o.inward_normal(3), nalgebra::Vector2::new(1.0, 0.0));
}

#[test]
fn grasp_toml_and_json_give_the_same_problem() {
    let a = toml(GRASP_TOML).unwrap();
    assert_eq!(a, json(GRASP_JSON).unwrap());
    let Problem::Grasp(g) = a else { panic!() };
    assert_eq!((g.restarts, g.keep, g.seed), (20, 5, 1));
    assert_eq!(g.cost, GripperCost::Compact);
    assert_eq!(g.objects[0].t_given, vec![true, false]);
    assert_eq!(g.objects[0].object.contacts[1].t, 0.5);
    // The first object is written clockwise; edge indices keep the written order.
    assert!(g.objects[0].object.polygon.was_reversed());
    assert_eq!(
        g.objects[0].object.vertices_as_written[1],
        nalgebra::Point2::new(0.0, 2.0)
    );
    assert_eq!(
        g.objects[0].object.inward_normal(0),
        nalgebra::Vector2::new(1.0, 0.0)
    );
    assert_eq!(g.objects[1].pose.theta, 0.5);
}

#[test]
fn grasp_defaults_follow_the_contract_example() {
    let text = r#"kind = "grasp"
[[objects]]
polygon = { rectangle = [2.0, 1.0] }
contacts = [ { edge = 3, jaw = 0 }, { edge = 1, jaw = 1 } ]
"#;
    let Problem::Grasp(g) = toml(text).unwrap() else {
        panic!()
    };
    assert_eq!((g.friction, g.preload, g.cost_weight), (0.3, 1.0, 1.0));
    assert_eq!((g.restarts, g.keep, g.seed), (20, 5, 1));
    assert!(!g.torque_robust && g.wrench == [0.0; 3] && g.cost == GripperCost::Compact);
    assert_eq!(g.objects[0].pose, effopt::geometry::Pose::identity());
}

#[test]
fn load_problem_reads_files_by_extension() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("a.toml");
    let j = dir.path().join("a.JSON");
    std::fs::write(&t, CONTACT_TOML).unwrap();
    std::fs::write(&j, CONTACT_JSON).unwrap();
    assert_eq!(load_problem(&t).unwrap(), load_problem(&j).unwrap());
    let other = dir.path().join("a.yaml");
    std::fs::write(&other, CONTACT_TOML).unwrap();
    let e = load_problem(&other).unwrap_err();
    assert!(matches!(e, LoadError::UnknownFormat { .. }), "{e}");
    assert!(e.to_string().contains("a.yaml") && e.to_string().contains("*.toml or *.json"));
    let e = load_problem(dir.path().join("missing.toml")).unwrap_err();
    assert!(matches!(e, LoadError::Read { .. }) && e.to_string().contains("missing.toml"));
}

// ---- syntax and kind -----------------------------------------------------------------------

#[test]
fn toml_syntax_error_has_a_location() {
    let text = edit(CONTACT_TOML, "h = 0.5", "h = ");
    let e = toml(&text).unwrap_err();
    assert!(matches!(e, LoadError::Syntax { .. }), "{e}");
    assert_eq!(e.location().unwrap().line, loc(&text, "h = ").line);
    assert!(e.to_string().starts_with("p.toml:18:"), "{e}");
}

#[test]
fn json_syntax_error_has_a_location() {
    let text = edit(
        CONTACT_JSON,
        "{\"term\": \"constant\"}",
        "{\"term\": \"constant\"},",
    );
    let e = json(&text).unwrap_err();
    assert!(matches!(e, LoadError::Syntax { .. }), "{e}");
    assert_eq!(e.location().unwrap().line, 20);
    // JSON has no NaN literal: a syntax error too.
    let e = json(&edit(CONTACT_JSON, "\"h\": 0.5", "\"h\": NaN")).unwrap_err();
    assert!(matches!(e, LoadError::Syntax { .. }), "{e}");
    assert!(matches!(json("").unwrap_err(), LoadError::Syntax { .. }));
}

#[test]
fn missing_kind() {
    let text = CONTACT_TOML.replacen("kind = \"contact\"\n", "", 1);
    bad_toml(&text, "(top level)", None, "`kind` is missing");
}

#[test]
fn wrong_kind_with_hint() {
    let text = edit(GRASP_TOML, "kind = \"grasp\"", "kind = \"grasps\"");
    bad_toml(&text, "kind", Some("\"grasps\""), "did you mean `grasp`?");
    let text = edit(GRASP_JSON, "\"kind\": \"grasp\"", "\"kind\": 3");
    bad_json(&text, "kind", Some("3, \"friction\""), "not a string");
}

#[test]
fn json_top_level_must_be_an_object() {
    bad_json("  [1, 2]", "(top level)", Some("[1, 2]"), "not an object");
}

// ---- structure -----------------------------------------------------------------------------

#[test]
fn unknown_field_with_hint() {
    let text = edit(CONTACT_TOML, "tangent = [0.0, 1.0]", "tangnet = [0.0, 1.0]");
    bad_toml(
        &text,
        "steps[1].contacts[0].tangnet",
        Some("tangnet"),
        "did you mean `tangent`?",
    );
    let text = edit(CONTACT_JSON, "\"tangent\": [0, 1]", "\"tangnet\": [0, 1]");
    bad_json(
        &text,
        "steps[1].contacts[0].tangnet",
        Some("\"tangnet\": |[0, 1]"),
        "did you mean `tangent`?",
    );
}

#[test]
fn unknown_field_without_close_name() {
    let text = format!("colour = \"red\"\n{CONTACT_TOML}");
    let m = bad_toml(&text, "colour", Some("colour"), "unknown field `colour`");
    assert!(!m.contains("did you mean"), "{m}");
}

#[test]
fn missing_steps() {
    let text = r#"kind = "contact"
[effector]
dofs = ["x"]
"#;
    bad_toml(text, "steps", None, "required field `steps` is missing");
}

#[test]
fn empty_steps() {
    let text = r#"{"kind": "contact", "effector": {"dofs": ["x"]}, "steps": []}"#;
    bad_json(text, "steps", Some("[]"), "N_t = 0");
}

#[test]
fn one_step_is_too_few() {
    let mut text = CONTACT_TOML.to_owned();
    let cut = text.find("[[steps]]\npose = [0.0, 0.1").unwrap();
    let end = text.find("[[obstacles]]").unwrap();
    text.replace_range(cut..end, "");
    let text = text.replace(
        "initial_guess = [[0, 0, 0], [0, 0, 0.1], [0, 0, 0.2]]\n",
        "",
    );
    bad_toml(&text, "steps", None, "N_t = 0");
}

#[test]
fn missing_objects() {
    let text = "kind = \"grasp\"\nfriction = 0.3\n";
    bad_toml(text, "objects", None, "required field `objects` is missing");
}

#[test]
fn empty_objects() {
    let text = r#"{"kind": "grasp-quality", "objects": []}"#;
    bad_json(text, "objects", Some("[]"), "no objects");
}

#[test]
fn wrong_type() {
    let text = edit(CONTACT_TOML, "h = 0.5", "h = \"half\"");
    bad_toml(&text, "steps[1].h", Some("\"half\""), "h must be a number");
}

#[test]
fn wrong_array_length() {
    let text = edit(CONTACT_TOML, "pose = [0.0, 0.1, 0.0]", "pose = [0.0, 0.1]");
    bad_toml(
        &text,
        "steps[1].pose",
        Some("[0.0, 0.1]"),
        "array of length 3",
    );
}

#[test]
fn first_step_needs_an_object() {
    let text = edit(
        CONTACT_TOML,
        "object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\npose = [0.0, 0.0, 0.0]",
        "pose = [0.0, 0.0, 0.0]",
    );
    bad_toml(&text, "steps[0].object", None, "step 0 has no object");
}

#[test]
fn different_contact_counts() {
    let text = edit(
        CONTACT_TOML,
        "contacts = [ { point = [0.0, 0.6], tangent = [0.0, 1.0] } ]",
        "contacts = [ { point = [0.0, 0.6], tangent = [0.0, 1.0] }, \
         { point = [0.0, 0.7], tangent = [0.0, 1.0] } ]",
    );
    bad_toml(
        &text,
        "steps[1].contacts",
        Some("[ { point = [0.0, 0.6]"),
        "step 0 has 1",
    );
}

#[test]
fn no_contacts() {
    let text = edit(
        CONTACT_TOML,
        "contacts = [ { point = [0.0, 0.6], tangent = [0.0, 1.0] } ]",
        "contacts = []",
    );
    bad_toml(&text, "steps[1].contacts", Some("[]"), "no contacts");
}
