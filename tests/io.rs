//! Problem-file loading: one test per bad-input case of issue 7 (the field path and, where the
//! parser knows it, the line and column of the message), TOML/JSON round trips of every kind,
//! and a property test that no text panics the parser and validator.

mod io_common;

use effopt::contact::{CostKind, Parameterization};
use effopt::grasp::problem::{GripperCost, Jaw};
use effopt::io::{load_problem, LoadError, LoadOptions, Location, Problem};
use io_common::*;
use std::sync::Arc;

/// Asserts a TOML text fails on `field`, located at `at` (the first, unique occurrence of that
/// text), with `words` in the message; returns the message.
fn bad_toml(text: &str, field: &str, at: Option<&str>, words: &str) -> String {
    let e = toml(text).expect_err("the text must be refused");
    check(&e, text, field, at, words);
    e.to_string()
}

fn bad_json(text: &str, field: &str, at: Option<&str>, words: &str) -> String {
    let e = json(text).expect_err("the text must be refused");
    check(&e, text, field, at, words);
    e.to_string()
}

fn check(e: &LoadError, text: &str, field: &str, at: Option<&str>, words: &str) {
    let msg = e.to_string();
    assert!(matches!(e, LoadError::Invalid { .. }), "{msg}");
    assert_eq!(e.field().unwrap().to_string(), field, "{msg}");
    assert!(msg.contains(&format!(": {field}: ")), "{msg}");
    assert!(msg.contains(words), "{msg:?} lacks {words:?}");
    let l = e.location().expect("a location");
    if let Some(at) = at {
        assert_eq!(l, loc(text, at), "{msg}");
    }
    assert!(msg.starts_with(&format!("{}:{}:{}: ", e.file().display(), l.line, l.column)));
}

fn contact(p: Problem) -> effopt::contact::ContactProblem {
    match p {
        Problem::Contact(c) => c,
        other => panic!("not a contact problem: {other:?}"),
    }
}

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
    bad_toml(&text, "steps[1].h", Some("\"half\""), "invalid type");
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

// ---- numbers -------------------------------------------------------------------------------

#[test]
fn zero_length_tangent() {
    let text = edit(CONTACT_TOML, "tangent = [0.0, 1.0]", "tangent = [0.0, 0.0]");
    bad_toml(
        &text,
        "steps[1].contacts[0].tangent",
        Some("tangent = |[0.0, 0.0]"),
        "zero length",
    );
    let text = edit(CONTACT_JSON, "\"tangent\": [0, 1]", "\"tangent\": [0, 0]");
    bad_json(
        &text,
        "steps[1].contacts[0].tangent",
        Some("\"tangent\": |[0, 0]"),
        "zero length",
    );
}

#[test]
fn nan_anywhere_in_toml() {
    let text = edit(
        CONTACT_TOML,
        "pose = [0.0, 0.1, 0.0]",
        "pose = [0.0, nan, 0.0]",
    );
    bad_toml(&text, "steps[1].pose[1]", Some("nan"), "NaN or infinite");
    let text = edit(QUALITY_TOML, "theta = 0.0", "theta = -nan");
    bad_toml(&text, "objects[0].theta", Some("-nan"), "NaN or infinite");
}

#[test]
fn infinity_anywhere_in_toml() {
    let text = edit(CONTACT_TOML, "h = 0.5", "h = inf");
    bad_toml(&text, "steps[1].h", Some("inf"), "NaN or infinite");
    let text = edit(
        GRASP_TOML,
        "wrench = [0.0, 0.0, 0.0]",
        "wrench = [0.0, 0.0, -inf]",
    );
    bad_toml(&text, "wrench[2]", Some("-inf"), "NaN or infinite");
    // An overflowing literal is infinite too.
    let text = edit(GRASP_TOML, "cost_weight = 1.0", "cost_weight = 1e400");
    bad_toml(&text, "cost_weight", Some("1e400"), "NaN or infinite");
}

#[test]
fn overflowing_number_in_json() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"h\": 1e400");
    bad_json(&text, "steps[1].h", Some("1e400"), "too large");
}

#[test]
fn zero_and_negative_h() {
    for v in ["0.0", "-1.0"] {
        let text = edit(CONTACT_TOML, "h = 0.5", &format!("h = {v}"));
        bad_toml(&text, "steps[1].h", Some(&format!("h = |{v}")), "h > 0");
    }
}

#[test]
fn negative_rate_limits() {
    let text = edit(CONTACT_TOML, "max_speed = 1.0", "max_speed = -1.0");
    bad_toml(
        &text,
        "effector.max_speed",
        Some("max_speed = |-1.0"),
        ">= 0",
    );
    let text = edit(CONTACT_TOML, "max_turn_rate = 0.5", "max_turn_rate = -0.5");
    bad_toml(
        &text,
        "effector.max_turn_rate",
        Some("max_turn_rate = |-0.5"),
        ">= 0",
    );
}

#[test]
fn negative_weight() {
    let text = edit(CONTACT_TOML, "weight = 0.5", "weight = -0.5");
    bad_toml(
        &text,
        "cost[1].weight",
        Some("weight = |-0.5"),
        "weight >= 0",
    );
    let text = edit(GRASP_TOML, "cost_weight = 1.0", "cost_weight = -1.0");
    bad_toml(&text, "cost_weight", Some("cost_weight = |-1.0"), ">= 0");
}

#[test]
fn negative_friction() {
    let text = edit(GRASP_TOML, "friction = 0.3", "friction = -0.3");
    bad_toml(&text, "friction", Some("-0.3"), "friction coefficient >= 0");
    let text = edit(QUALITY_JSON, "\"friction\": 0.3", "\"friction\": -0.3");
    bad_json(&text, "friction", Some("-0.3"), "friction coefficient >= 0");
}

#[test]
fn preload_must_be_positive() {
    for v in ["0.0", "-1.0"] {
        let text = edit(QUALITY_TOML, "preload = 1.0", &format!("preload = {v}"));
        bad_toml(
            &text,
            "preload",
            Some(&format!("preload = |{v}")),
            "preload > 0",
        );
    }
}

#[test]
fn solver_tolerance_and_iterations() {
    let text = edit(CONTACT_TOML, "tolerance = 1e-6", "tolerance = 0.0");
    bad_toml(
        &text,
        "solver.tolerance",
        Some("tolerance = |0.0"),
        "tolerance > 0",
    );
    let text = edit(CONTACT_TOML, "max_iterations = 100", "max_iterations = 0");
    bad_toml(
        &text,
        "solver.max_iterations",
        Some("max_iterations = |0"),
        "from 1 to",
    );
}

// ---- polygons ------------------------------------------------------------------------------

#[test]
fn polygon_with_too_few_vertices() {
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = [[3.0, 0.0], [4.0, 0.0]]",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon",
        Some("[[3.0, 0.0], [4.0, 0.0]]"),
        "2 vertices",
    );
}

#[test]
fn polygon_with_repeated_vertex() {
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0], [3.0, 0.0]]",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon[3]",
        None,
        "vertex 3 repeats vertex 0",
    );
}

#[test]
fn polygon_with_zero_area() {
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = [[3.0, 0.0], [4.0, 0.0], [5.0, 0.0]]",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon",
        Some("[[3.0, 0.0], [4.0"),
        "zero area",
    );
}

#[test]
fn self_intersecting_polygon() {
    let text = edit(
        GRASP_JSON,
        "[[0, 0], [0, 2], [2, 2], [2, 0]]",
        "[[0, 0], [3, 2], [0, 2], [2, 0]]",
    );
    bad_json(
        &text,
        "objects[0].polygon",
        Some("[[0, 0], [3, 2]"),
        "not simple",
    );
}

#[test]
fn shape_shorthand_errors() {
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = { regular = 2, radius = 1.0 }",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon.regular",
        Some("2, radius"),
        "from 3 to 10000",
    );
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = { regular = 5, radius = -1.0 }",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon.radius",
        Some("radius = |-1.0"),
        "positive radius",
    );
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = { regular = 5, raduis = 1.0 }",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon.raduis",
        Some("raduis"),
        "did you mean `radius`?",
    );
}

// ---- DOFs, terms, indices ------------------------------------------------------------------

#[test]
fn unknown_dof_with_hint() {
    let text = edit(
        CONTACT_TOML,
        "dofs = [\"x\", \"theta\"]",
        "dofs = [\"x\", \"thetta\"]",
    );
    bad_toml(
        &text,
        "effector.dofs[1]",
        Some("\"thetta\""),
        "did you mean `theta`?",
    );
}

#[test]
fn empty_dof_list() {
    let text = edit(CONTACT_TOML, "dofs = [\"x\", \"theta\"]", "dofs = []");
    bad_toml(&text, "effector.dofs", Some("[]"), "empty");
}

#[test]
fn duplicate_dof() {
    let text = edit(
        CONTACT_TOML,
        "dofs = [\"x\", \"theta\"]",
        "dofs = [\"x\", \"x\"]",
    );
    bad_toml(&text, "effector.dofs[1]", None, "listed twice");
}

#[test]
fn unknown_cost_term_with_hint() {
    let text = edit(CONTACT_TOML, "term = \"proximity\"", "term = \"proximty\"");
    bad_toml(
        &text,
        "cost[0].term",
        Some("\"proximty\""),
        "did you mean `proximity`?",
    );
}

#[test]
fn cost_field_for_another_term() {
    let text = edit(
        CONTACT_TOML,
        "term = \"constant\"",
        "term = \"constant\"\ndirection = [1, 0]",
    );
    bad_toml(&text, "cost[3].direction", Some("[1, 0]"), "does not apply");
}

#[test]
fn path_length_contact_index_out_of_range() {
    let text = edit(CONTACT_TOML, "contacts = [0]", "contacts = [1]");
    bad_toml(
        &text,
        "cost[2].contacts[0]",
        Some("contacts = [|1]"),
        "from 0 to 0",
    );
    let text = edit(CONTACT_TOML, "contacts = [0]", "contacts = [-1]");
    bad_toml(
        &text,
        "cost[2].contacts[0]",
        Some("contacts = [|-1]"),
        "out of range",
    );
}

#[test]
fn edge_index_out_of_range() {
    let text = edit(QUALITY_TOML, "edge = 1,", "edge = 4,");
    bad_toml(
        &text,
        "objects[0].contacts[1].edge",
        Some("4,"),
        "from 0 to 3",
    );
}

#[test]
fn t_outside_the_edge() {
    let text = edit(QUALITY_TOML, "edge = 1, t = 0.5", "edge = 1, t = 1.5");
    bad_toml(
        &text,
        "objects[0].contacts[1].t",
        Some("1.5"),
        "t in [0, 1]",
    );
    let text = edit(GRASP_JSON, "\"t\": 0.25", "\"t\": -0.25");
    bad_json(
        &text,
        "objects[1].contacts[1].t",
        Some("-0.25"),
        "t in [0, 1]",
    );
}

#[test]
fn t_is_required_for_grasp_quality() {
    let text = edit(QUALITY_TOML, "edge = 1, t = 0.5,", "edge = 1,");
    bad_toml(&text, "objects[0].contacts[1].t", None, "`t` is missing");
}

#[test]
fn jaw_out_of_range() {
    let text = edit(QUALITY_TOML, "jaw = 1", "jaw = 2");
    bad_toml(
        &text,
        "objects[0].contacts[1].jaw",
        Some("2 }"),
        "from 0 to 1",
    );
}

#[test]
fn a_jaw_without_contacts() {
    let text = edit(
        GRASP_TOML,
        "{ edge = 1, jaw = 1, t = 0.25 }",
        "{ edge = 1, jaw = 0, t = 0.25 }",
    );
    bad_toml(
        &text,
        "objects[1].contacts",
        Some("[ { edge = 2, jaw = 0 }"),
        "no contact is on jaw 1",
    );
}

#[test]
fn grasp_settings() {
    let text = edit(GRASP_TOML, "cost = \"compact\"", "cost = \"compcat\"");
    bad_toml(
        &text,
        "cost",
        Some("\"compcat\""),
        "did you mean `compact`?",
    );
    let text = edit(GRASP_TOML, "keep = 5", "keep = 50");
    bad_toml(&text, "keep", Some("50"), "at most `restarts`");
    let text = edit(GRASP_TOML, "restarts = 20", "restarts = 0");
    bad_toml(&text, "restarts", Some("restarts = |0"), "from 1 to 100000");
}

// ---- Sec. 2.1.1 semantics ------------------------------------------------------------------

#[test]
fn contact_point_off_the_boundary() {
    let text = edit(CONTACT_TOML, "point = [0.0, 0.6]", "point = [0.1, 0.6]");
    bad_toml(
        &text,
        "steps[1].contacts[0].point",
        Some("[0.1, 0.6]"),
        "away from the boundary",
    );
    // Within the documented tolerance (1e-6 of the object's size) the point is accepted.
    let text = edit(CONTACT_TOML, "point = [0.0, 0.6]", "point = [1e-7, 0.6]");
    assert!(toml(&text).is_ok());
}

#[test]
fn tangent_not_along_the_edge() {
    let text = edit(CONTACT_TOML, "tangent = [0.0, 1.0]", "tangent = [0.1, 1.0]");
    bad_toml(
        &text,
        "steps[1].contacts[0].tangent",
        Some("[0.1, 1.0]"),
        "not along",
    );
}

#[test]
fn vertex_tangent_pointing_into_the_object() {
    let text = edit(
        CONTACT_TOML,
        "tangent = [1.0, -1.0]",
        "tangent = [1.0, 1.0]",
    );
    bad_toml(
        &text,
        "steps[2].contacts[0].tangent",
        Some("tangent = |[1.0, 1.0]"),
        "points into the object",
    );
    let text = edit(
        CONTACT_JSON,
        "\"tangent\": [1, -1]",
        "\"tangent\": [-1, -0.5]",
    );
    bad_json(
        &text,
        "steps[2].contacts[0].tangent",
        Some("[-1, -0.5]"),
        "points into",
    );
}

#[test]
fn reduced_needs_fewer_contacts_than_dofs() {
    let text = edit(CONTACT_TOML, "dofs = [\"x\", \"theta\"]", "dofs = [\"x\"]");
    bad_toml(
        &text,
        "solver.parameterization",
        Some("\"reduced\""),
        "N_c = 1 and N_d = 1",
    );
    let ok = edit(
        &text,
        "parameterization = \"reduced\"",
        "parameterization = \"full\"",
    );
    assert!(toml(&ok).is_ok());
}

#[test]
fn unknown_parameterization() {
    let text = edit(
        CONTACT_TOML,
        "parameterization = \"reduced\"",
        "parameterization = \"redcued\"",
    );
    bad_toml(
        &text,
        "solver.parameterization",
        Some("\"redcued\""),
        "did you mean `reduced`?",
    );
}

#[test]
fn initial_guess_length() {
    let text = edit(
        CONTACT_TOML,
        "initial_guess = [[0, 0, 0], [0, 0, 0.1], [0, 0, 0.2]]",
        "initial_guess = [[0, 0, 0], [0, 0, 0.1]]",
    );
    bad_toml(
        &text,
        "solver.initial_guess",
        Some("[[0, 0, 0], [0, 0, 0.1]]"),
        "N_t + 1 = 3",
    );
}

// ---- limits --------------------------------------------------------------------------------

fn many_steps(n: usize) -> String {
    let mut s = String::from("kind = \"contact\"\n[effector]\ndofs = [\"theta\"]\n");
    for k in 0..n {
        s.push_str("[[steps]]\n");
        if k == 0 {
            s.push_str("object = { rectangle = [2.0, 2.0] }\n");
        }
        s.push_str("pose = [0, 0, 0]\ncontacts = [ { point = [-1, 0], tangent = [0, 1] } ]\n");
    }
    s
}

#[test]
fn too_many_steps() {
    assert!(toml(&many_steps(10_000)).is_ok());
    bad_toml(
        &many_steps(10_001),
        "steps",
        None,
        "more than the limit of 10000",
    );
}

#[test]
fn too_many_vertices() {
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = { regular = 10001, radius = 1.0 }",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon.regular",
        Some("regular = |10001"),
        "from 3 to 10000",
    );
    let verts: Vec<String> = (0..10_001)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 10_001.0;
            format!("[{}, {}]", a.cos(), a.sin())
        })
        .collect();
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        &format!("polygon = [{}]", verts.join(", ")),
    );
    bad_toml(&text, "obstacles[0].polygon", None, "10001 vertices");
}

#[test]
fn too_many_objects() {
    let mut text = String::from("kind = \"grasp\"\n");
    for _ in 0..101 {
        text.push_str(
            "[[objects]]\npolygon = { rectangle = [1, 1] }\n\
             contacts = [ { edge = 3, jaw = 0 }, { edge = 1, jaw = 1 } ]\n",
        );
    }
    bad_toml(
        &text,
        "objects",
        None,
        "101 objects, more than the limit of 100",
    );
}

#[test]
fn too_many_restarts() {
    let text = edit(GRASP_TOML, "restarts = 20", "restarts = 100001");
    bad_toml(&text, "restarts", Some("100001"), "from 1 to 100000");
}

#[test]
fn too_many_contacts_per_step() {
    let contacts = vec!["{ point = [0.0, 0.5], tangent = [0.0, 1.0] }"; 65].join(", ");
    let text = edit(
        CONTACT_TOML,
        "contacts = [ { point = [0.0, 0.5], tangent = [0.0, 2.0] } ]",
        &format!("contacts = [{contacts}]"),
    );
    bad_toml(
        &text,
        "steps[0].contacts",
        None,
        "65 contacts, more than the limit of 64",
    );
}

#[test]
fn oversized_file_is_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(64 * 1024 * 1024 + 1).unwrap(); // sparse: no disk space used
    let e = load_problem(&path).unwrap_err();
    assert!(matches!(e, LoadError::FileTooLarge { .. }), "{e}");
    assert!(e.to_string().contains("huge.toml"));
    // Smaller limits can be asked for.
    let small = dir.path().join("small.toml");
    std::fs::write(&small, CONTACT_TOML).unwrap();
    let mut opts = LoadOptions::default();
    opts.limits.max_file_bytes = 100;
    let e = effopt::io::load_problem_with(&small, &opts).unwrap_err();
    assert!(matches!(e, LoadError::FileTooLarge { size, limit: 100, .. } if size > 100));
}

#[test]
fn location_is_one_based() {
    let text = edit(CONTACT_TOML, "kind = \"contact\"", "kind = \"contract\"");
    let e = toml(&text).unwrap_err();
    assert_eq!(e.location(), Some(Location { line: 1, column: 8 }));
    assert!(e.to_string().contains("did you mean `contact`?"), "{e}");
}

// ---- no input panics ----------------------------------------------------------------------

mod never_panics {
    use super::io_common::*;
    use effopt::io::{parse_str, Format};
    use proptest::prelude::*;
    use proptest::sample::Index;
    use std::path::Path;

    const BASES: [(&str, Format); 6] = [
        (CONTACT_TOML, Format::Toml),
        (CONTACT_JSON, Format::Json),
        (QUALITY_TOML, Format::Toml),
        (QUALITY_JSON, Format::Json),
        (GRASP_TOML, Format::Toml),
        (GRASP_JSON, Format::Json),
    ];

    /// Numbers that stress validation: zeros, signs, extremes, overflow, non-finite literals.
    const NUMBERS: [&str; 16] = [
        "0",
        "-0.0",
        "1",
        "-1",
        "2",
        "0.5",
        "1.5",
        "-1e-320",
        "1e308",
        "-1e308",
        "1e400",
        "9223372036854775808",
        "-9223372036854775809",
        "nan",
        "inf",
        "64",
    ];

    fn parse(text: &str, format: Format) {
        // The error's text and location must be computable too.
        if let Err(e) = parse_str(text, format, Path::new("fuzz")) {
            let _ = (e.to_string(), e.location(), e.field());
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        #[test]
        fn mutated_problem_texts(
            base in 0usize..6,
            edits in prop::collection::vec(
                (any::<Index>(), 0u8..3, "[\\[\\]{}=,:\"0-9a-z_.\\- \n]{0,8}"),
                1..6,
            ),
        ) {
            let (text, format) = BASES[base];
            let mut t = text.to_owned();
            for (at, op, s) in edits {
                let i = at.index(t.len() + 1);
                match op {
                    0 => t.insert_str(i, &s),
                    1 => t.replace_range(i..(i + s.len()).min(t.len()), ""),
                    _ => t.replace_range(i..(i + s.len()).min(t.len()), &s),
                }
            }
            parse(&t, format);
        }

        #[test]
        fn numbers_replaced(base in 0usize..6, picks in prop::collection::vec((any::<Index>(), 0usize..16), 1..8)) {
            let (text, format) = BASES[base];
            // Replace whole numeric tokens, so that the syntax stays mostly valid and the
            // validator sees extreme values in every field.
            let mut tokens: Vec<(usize, usize)> = Vec::new();
            let b = text.as_bytes();
            let mut i = 0;
            while i < b.len() {
                if b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
                    let s = i;
                    while i < b.len() && (b[i].is_ascii_alphanumeric() || b"+-.".contains(&b[i])) {
                        i += 1;
                    }
                    tokens.push((s, i));
                } else {
                    i += 1;
                }
            }
            let mut chosen: Vec<((usize, usize), &str)> =
                picks.iter().map(|(at, n)| (tokens[at.index(tokens.len())], NUMBERS[*n])).collect();
            chosen.sort_by_key(|c| std::cmp::Reverse(c.0 .0));
            chosen.dedup_by_key(|c| c.0 .0);
            let mut t = text.to_owned();
            for ((s, e), n) in chosen {
                t.replace_range(s..e, n);
            }
            parse(&t, format);
        }

        #[test]
        fn arbitrary_texts(s in "\\PC{0,300}") {
            parse(&s, Format::Toml);
            parse(&s, Format::Json);
        }
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!(
            "kind = \"contact\"\nx = {}{}",
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        parse(&deep, Format::Toml);
        let deep = format!(
            "{{\"kind\": \"contact\", \"x\": {}{}}}",
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        parse(&deep, Format::Json);
    }
}
