//! Single values checked on their own: every number finite (NaN, infinities and
//! overflowing literals refused in TOML and JSON), of the right type, and non-zero or positive
//! where the thesis needs it (tangents, directions, widths, tolerances, preload, `h`, speed and
//! turn-rate limits, weights, friction, seed); DOF lists non-empty, without repeats or unknown
//! names; and every index and count in its range (contact, edge and jaw indices, `t`, `keep`,
//! `restarts`, `max_iterations`, the initial guess's length).

use crate::{contact, edit, grasp, refused, solve_refused, CONTACT_JSON, QUALITY};

// ---- numbers ---------------------------------------------------------------------------------

#[test]
fn zero_tangent() {
    let text = contact(
        "{ point = [0.0, 3.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 3.0], tangent = [0.0, 0.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[3].contacts[1].tangent",
        "[0.0, 3.0], tangent = |[0.0, 0.0]",
        "zero length",
    );
}

#[test]
fn zero_motion_direction() {
    let text = contact(
        "term = \"proximity\"",
        "term = \"motion\"\ndirection = [0, 0]",
    );
    refused(
        "p.toml",
        &text,
        "cost[0].direction",
        "|[0, 0]",
        "zero length",
    );
}

#[test]
fn zero_rectangle_width() {
    let text = contact(
        "polygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "polygon = { rectangle = [0.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon.rectangle[0]",
        "rectangle = [|0.0, 1.0]",
        "width is 0",
    );
}

#[test]
fn zero_tolerance() {
    let text = contact("tolerance = 1e-6", "tolerance = 0.0");
    refused(
        "p.toml",
        &text,
        "solver.tolerance",
        "tolerance = |0.0",
        "tolerance > 0",
    );
}

#[test]
fn zero_preload() {
    let text = grasp("preload = 1.0", "preload = 0.0");
    refused("g.toml", &text, "preload", "preload = |0.0", "preload > 0");
}

#[test]
fn nan_in_a_pose() {
    let text = contact("pose = [0.0, 0.2, 0.0]", "pose = [0.0, nan, 0.0]");
    refused(
        "p.toml",
        &text,
        "steps[2].pose[1]",
        "|nan",
        "NaN or infinite",
    );
}

#[test]
fn infinity_in_a_rate_limit() {
    let text = contact("max_speed = 1.0", "max_speed = inf");
    refused(
        "p.toml",
        &text,
        "effector.max_speed",
        "|inf",
        "NaN or infinite",
    );
}

#[test]
fn minus_infinity_in_a_contact_point() {
    let text = contact("point = [2.0, 0.0]", "point = [-inf, 0.0]");
    refused(
        "p.toml",
        &text,
        "steps[1].contacts[0].point[0]",
        "|-inf",
        "NaN or infinite",
    );
}

#[test]
fn overflowing_literal() {
    let text = contact("max_turn_rate = 0.5", "max_turn_rate = 1e400");
    refused(
        "p.toml",
        &text,
        "effector.max_turn_rate",
        "|1e400",
        "NaN or infinite",
    );
}

#[test]
fn nan_in_a_grasp_file() {
    let text = grasp("friction = 0.3", "friction = nan");
    refused("g.toml", &text, "friction", "|nan", "NaN or infinite");
}

#[test]
fn overflowing_number_in_json() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"h\": 1e400");
    let stderr = solve_refused(&[("p.json", &text)]).0;
    assert!(stderr.contains("p.json:7:"), "{stderr}");
}

#[test]
fn number_of_wrong_type() {
    let text = contact("h = 0.5", "h = \"one\"");
    refused(
        "p.toml",
        &text,
        "steps[1].h",
        "h = |\"one\"",
        "h must be a number, not string",
    );
}

#[test]
fn float_where_an_integer_is_expected() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 2.0, jaw = 1 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[1].edge",
        "edge = |2.0",
        "edge must be a whole number",
    );
}

// ---- DOFs, h, limits, weights ----------------------------------------------------------------

#[test]
fn unknown_dof_with_hint() {
    let text = contact(
        "dofs = [\"x\", \"y\", \"theta\"]",
        "dofs = [\"x\", \"y\", \"thet\"]",
    );
    refused(
        "p.toml",
        &text,
        "effector.dofs[2]",
        "|\"thet\"",
        "did you mean `theta`",
    );
}

#[test]
fn empty_dof_list() {
    let text = contact("dofs = [\"x\", \"y\", \"theta\"]", "dofs = []");
    refused(
        "p.toml",
        &text,
        "effector.dofs",
        "dofs = |[]",
        "DOF list is empty",
    );
}

#[test]
fn repeated_dof() {
    let text = contact("dofs = [\"x\", \"y\", \"theta\"]", "dofs = [\"x\", \"x\"]");
    refused(
        "p.toml",
        &text,
        "effector.dofs[1]",
        "\"x\", |\"x\"",
        "listed twice",
    );
}

#[test]
fn zero_h() {
    let text = contact("h = 0.5", "h = 0.0");
    refused("p.toml", &text, "steps[1].h", "h = |0.0", "h > 0");
}

#[test]
fn negative_h() {
    let text = contact("h = 0.5", "h = -1.0");
    refused("p.toml", &text, "steps[1].h", "h = |-1.0", "h > 0");
}

#[test]
fn negative_speed_limit() {
    let text = contact("max_speed = 1.0", "max_speed = -1.0");
    refused(
        "p.toml",
        &text,
        "effector.max_speed",
        "max_speed = |-1.0",
        ">= 0",
    );
}

#[test]
fn negative_turn_rate_limit() {
    let text = contact("max_turn_rate = 0.5", "max_turn_rate = -0.5");
    refused("p.toml", &text, "effector.max_turn_rate", "|-0.5", ">= 0");
}

#[test]
fn negative_cost_weight() {
    let text = contact("weight = 1.0", "weight = -1.0");
    refused(
        "p.toml",
        &text,
        "cost[0].weight",
        "weight = |-1.0",
        "weight >= 0",
    );
}

#[test]
fn negative_friction() {
    let text = grasp("friction = 0.3", "friction = -0.3");
    refused("g.toml", &text, "friction", "|-0.3", ">= 0");
}

#[test]
fn negative_gripper_cost_weight() {
    let text = grasp("cost_weight = 1.0", "cost_weight = -1.0");
    refused("g.toml", &text, "cost_weight", "|-1.0", ">= 0");
}

#[test]
fn negative_seed() {
    let text = grasp("seed = 1", "seed = -1");
    refused("g.toml", &text, "seed", "seed = |-1", "out of range");
}

// ---- indices and ranges ----------------------------------------------------------------------

#[test]
fn path_length_contact_index_out_of_range() {
    let text = contact(
        "term = \"proximity\"\nweight = 1.0",
        "term = \"path_length\"\ncontacts = [0, 2]",
    );
    refused(
        "p.toml",
        &text,
        "cost[0].contacts[1]",
        "[0, |2]",
        "out of range",
    );
}

#[test]
fn grasp_edge_index_out_of_range() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 4, jaw = 1 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[1].edge",
        "edge = |4",
        "from 0 to 3",
    );
}

#[test]
fn grasp_t_out_of_range() {
    let text = grasp("t = 0.5", "t = 1.5");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[0].t",
        "|1.5",
        "t in [0, 1]",
    );
}

#[test]
fn grasp_quality_t_out_of_range() {
    let text = edit(QUALITY, "{ edge = 1, t = 0.5", "{ edge = 1, t = -0.1");
    refused(
        "q.toml",
        &text,
        "objects[0].contacts[1].t",
        "|-0.1",
        "t in [0, 1]",
    );
}

#[test]
fn grasp_jaw_out_of_range() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 2, jaw = 2 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[1].jaw",
        "jaw = |2",
        "from 0 to 1",
    );
}

#[test]
fn grasp_jaw_without_contacts() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 2, jaw = 0 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts",
        "contacts = |[",
        "no contact is on jaw 1",
    );
}

#[test]
fn too_many_kept_solutions() {
    let text = grasp("keep = 2", "keep = 5");
    refused("g.toml", &text, "keep", "keep = |5", "from 1 to 4");
}

#[test]
fn zero_restarts() {
    let text = grasp("restarts = 4", "restarts = 0");
    refused(
        "g.toml",
        &text,
        "restarts",
        "restarts = |0",
        "from 1 to 100000",
    );
}

#[test]
fn zero_max_iterations() {
    let text = contact("max_iterations = 100", "max_iterations = 0");
    refused(
        "p.toml",
        &text,
        "solver.max_iterations",
        "max_iterations = |0",
        "from 1 to 1000000",
    );
}

#[test]
fn initial_guess_of_wrong_length() {
    let text = contact(
        "tolerance = 1e-6",
        "tolerance = 1e-6\ninitial_guess = [[0, 0, 0]]",
    );
    refused(
        "p.toml",
        &text,
        "solver.initial_guess",
        "|[[0, 0, 0]]",
        "N_t + 1 = 4",
    );
}
