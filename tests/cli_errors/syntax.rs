//! Input the parser or the name checks refuse: TOML and JSON syntax errors (with the
//! line:column of the fault), a missing, mistyped or misspelt `kind`, and unknown names (cost
//! terms, gripper costs, parameterizations, fields of tables and inline contacts) with a
//! did-you-mean hint when a known name is close, plus a `direction` where the cost term has none
//! or lacks one it needs.

use crate::{contact, edit, grasp, refused, refused_syntax, solve_refused, CONTACT_JSON};

// ---- syntax ----------------------------------------------------------------------------------

#[test]
fn toml_syntax_error() {
    let text = contact("h = 0.5", "h = = 0.5");
    refused_syntax("p.toml", &text, "h = |= 0.5");
}

#[test]
fn toml_unclosed_array() {
    let text = contact("pose = [0.0, 0.3, 0.0]", "pose = [0.0, 0.3, 0.0");
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains("p.toml:") && stderr.contains("syntax error"),
        "{stderr}"
    );
}

#[test]
fn toml_duplicate_key() {
    let text = contact("h = 0.5", "h = 0.5\nh = 0.6");
    refused_syntax("p.toml", &text, "|h = 0.6");
}

#[test]
fn json_syntax_error() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5,", "\"h\": 0.5,,");
    let stderr = solve_refused(&[("p.json", &text)]).0;
    assert!(
        stderr.contains("p.json:7:") && stderr.contains("syntax error"),
        "{stderr}"
    );
}

#[test]
fn json_nan_literal_is_a_syntax_error() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"h\": NaN");
    let stderr = solve_refused(&[("p.json", &text)]).0;
    assert!(
        stderr.contains("p.json:7:") && stderr.contains("syntax error"),
        "{stderr}"
    );
}

// ---- kind ------------------------------------------------------------------------------------

#[test]
fn wrong_kind_with_hint() {
    let text = contact("kind = \"contact\"", "kind = \"contakt\"");
    refused(
        "p.toml",
        &text,
        "kind",
        "|\"contakt\"",
        "did you mean `contact`",
    );
}

#[test]
fn kind_of_wrong_type() {
    let text = contact("kind = \"contact\"", "kind = 3");
    refused("p.toml", &text, "kind", "kind = |3", "not a string");
}

#[test]
fn missing_kind() {
    let text = contact("kind = \"contact\"\n", "");
    refused("p.toml", &text, "(top level)", "|name", "`kind` is missing");
}

// ---- names -----------------------------------------------------------------------------------

#[test]
fn unknown_cost_term_with_hint() {
    let text = contact("term = \"proximity\"", "term = \"proximty\"");
    refused(
        "p.toml",
        &text,
        "cost[0].term",
        "|\"proximty\"",
        "did you mean `proximity`",
    );
}

#[test]
fn unknown_gripper_cost_with_hint() {
    let text = grasp("cost = \"compact\"", "cost = \"compakt\"");
    refused(
        "g.toml",
        &text,
        "cost",
        "|\"compakt\"",
        "did you mean `compact`",
    );
}

#[test]
fn unknown_parameterization_with_hint() {
    let text = contact("parameterization = \"auto\"", "parameterization = \"ful\"");
    refused(
        "p.toml",
        &text,
        "solver.parameterization",
        "|\"ful\"",
        "did you mean `full`",
    );
}

#[test]
fn unknown_field_in_a_contact_with_hint() {
    let text = contact(
        "{ point = [0.0, 3.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 3.0], tangnet = [0.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[3].contacts[1].tangnet",
        "[0.0, 3.0], |tangnet",
        "did you mean `tangent`",
    );
}

#[test]
fn unknown_field_in_a_table_with_hint() {
    let text = contact("max_speed = 1.0", "max_sped = 1.0");
    refused(
        "p.toml",
        &text,
        "effector.max_sped",
        "|max_sped",
        "did you mean `max_speed`",
    );
}

#[test]
fn unknown_field_without_a_close_name_has_no_hint() {
    let text = contact("name = \"base\"", "colour = \"red\"");
    let msg = refused(
        "p.toml",
        &text,
        "colour",
        "|colour",
        "unknown field `colour`",
    );
    assert!(!msg.contains("did you mean"), "{msg}");
}

#[test]
fn unknown_grasp_field_with_hint() {
    let text = grasp("seed = 1", "sed = 1");
    refused("g.toml", &text, "sed", "|sed", "did you mean `seed`");
}

#[test]
fn unknown_json_field_with_hint() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"hh\": 0.5");
    let file = "p.json";
    let (stderr, _dir) = solve_refused(&[(file, &text)]);
    assert!(
        stderr.contains(":7:")
            && stderr.contains(": steps[1].hh: ")
            && stderr.contains("did you mean `h`"),
        "{stderr}"
    );
}

#[test]
fn direction_on_a_term_that_has_none() {
    let text = contact(
        "term = \"proximity\"",
        "term = \"proximity\"\ndirection = [0, 1]",
    );
    refused(
        "p.toml",
        &text,
        "cost[0].direction",
        "|[0, 1]",
        "does not apply",
    );
}

#[test]
fn motion_term_without_direction() {
    let text = contact("term = \"proximity\"", "term = \"motion\"");
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains(": cost[0].direction: ") && stderr.contains("needs a `direction`"),
        "{stderr}"
    );
}
