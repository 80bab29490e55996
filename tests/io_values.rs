//! Problem-file loading, part 2: one test per bad value of issue 7 (numbers, polygons, DOFs,
//! cost terms, indices, the semantic contact checks of thesis Sec. 2.1.1), each asserting the
//! field path and, where the parser knows it, the line and column in the message.

mod io_common;

use io_common::*;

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

#[test]
fn solver_smoothing_must_be_positive_and_is_read() {
    // The examples solve without smoothing; the field stays an option.
    let file = std::fs::read_to_string("problems/square-slide.toml").unwrap();
    let base = if file.contains("[solver]\n") {
        file.replacen("[solver]\n", "[solver]\nsmoothing = 0.05\n", 1)
    } else {
        format!("{file}\n[solver]\nsmoothing = 0.05\n")
    };
    let path = std::path::Path::new("s.toml");
    match effopt::io::parse_str(&base, effopt::io::Format::Toml, path).unwrap() {
        effopt::io::Problem::Contact(p) => assert_eq!(p.solver.smoothing, Some(0.05)),
        _ => panic!("not a contact problem"),
    }
    let bad = base.replace("smoothing = 0.05", "smoothing = -0.05");
    let err = effopt::io::parse_str(&bad, effopt::io::Format::Toml, path).unwrap_err();
    assert_eq!(
        err.field().unwrap().to_string(),
        "solver.smoothing",
        "{err}"
    );
}
