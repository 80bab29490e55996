//! The parts a problem must have, in the right numbers: steps (at least two, i.e.
//! N_t >= 1), the same number of contacts at every step, at least one contact, and a non-empty
//! `objects` list in a grasp file; then the semantic checks of thesis Sec. 2.1.1 that relate
//! contacts to the object: the point on the boundary, the tangent along the edge or pointing out
//! of the object at a vertex, no contact at a reflex vertex, and the reduced parameterization
//! only where N_c < N_d (Sec. 2.4).

use crate::{contact, edit, refused, solve_refused, CONTACT, GRASP};

// ---- steps and objects -----------------------------------------------------------------------

#[test]
fn missing_steps() {
    let text = format!(
        "{}[solver]\nmax_iterations = 5\n",
        &CONTACT[..CONTACT.find("[[steps]]").unwrap()]
    );
    refused(
        "p.toml",
        &text,
        "steps",
        "|kind",
        "required field `steps` is missing",
    );
}

#[test]
fn empty_steps() {
    let head = &CONTACT[..CONTACT.find("[effector]").unwrap()];
    let tail = &CONTACT[CONTACT.find("[effector]").unwrap()..CONTACT.find("[[steps]]").unwrap()];
    let text = format!("{head}steps = []\n{tail}");
    refused("p.toml", &text, "steps", "steps = |[]", "0 steps given");
}

#[test]
fn one_step_is_n_t_zero() {
    let cut = CONTACT.find("[[steps]]\npose = [0.0, 0.1").unwrap();
    let text = CONTACT[..cut].to_string();
    refused("p.toml", &text, "steps", "|[[steps]]", "N_t = 0");
}

#[test]
fn different_contact_counts() {
    let text = contact(
        "contacts = [ { point = [1.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 2.0], tangent = [0.0, 1.0] } ]",
        "contacts = [ { point = [1.0, 0.0], tangent = [-1.0, 0.0] } ]",
    );
    refused(
        "p.toml",
        &text,
        "steps[2].contacts",
        "|[ { point = [1.0, 0.0]",
        "step 2 has 1 contacts but step 0 has 2",
    );
}

#[test]
fn no_contacts() {
    let text = contact(
        "contacts = [ { point = [3.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 0.0], tangent = [0.0, 1.0] } ]",
        "contacts = []",
    );
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(stderr.contains(": steps[0].contacts: "), "{stderr}");
}

#[test]
fn grasp_missing_objects() {
    let text = GRASP[..GRASP.find("[[objects]]").unwrap()].to_string();
    refused(
        "g.toml",
        &text,
        "objects",
        "|kind",
        "required field `objects` is missing",
    );
}

#[test]
fn grasp_empty_objects() {
    let text = format!(
        "{}objects = []\n",
        &GRASP[..GRASP.find("[[objects]]").unwrap()]
    );
    refused("g.toml", &text, "objects", "objects = |[]", "no objects");
}

// ---- semantic checks of thesis Sec. 2.1.1 ----------------------------------------------------

#[test]
fn contact_point_off_the_boundary() {
    let text = contact("point = [0.0, 2.0]", "point = [0.1, 2.0]");
    refused(
        "p.toml",
        &text,
        "steps[2].contacts[1].point",
        "|[0.1, 2.0]",
        "away from the boundary",
    );
}

#[test]
fn tangent_not_along_the_edge() {
    let text = contact(
        "{ point = [0.0, 1.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 1.0], tangent = [1.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[1].contacts[1].tangent",
        "[0.0, 1.0], tangent = |[1.0, 1.0]",
        "not along the object's edge",
    );
}

#[test]
fn vertex_tangent_pointing_into_the_object() {
    let text = contact(
        "{ point = [0.0, 0.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 0.0], tangent = [1.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].contacts[1].tangent",
        "[0.0, 0.0], tangent = |[1.0, 1.0]",
        "points into the object",
    );
}

#[test]
fn contact_at_a_reflex_vertex() {
    // An L-shaped object: vertex [1, 1] is reflex, so no tangent is possible there.
    let text = contact(
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]",
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 3.0], [0.0, 3.0]]",
    );
    let text = edit(
        &text,
        "{ point = [3.0, 0.0], tangent = [-1.0, 0.0] }",
        "{ point = [1.0, 1.0], tangent = [-1.0, 0.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].contacts[0].tangent",
        "[1.0, 1.0], tangent = |[-1.0, 0.0]",
        "into the object",
    );
}

#[test]
fn reduced_parameterization_with_too_many_contacts() {
    let text = contact(
        "dofs = [\"x\", \"y\", \"theta\"]",
        "dofs = [\"x\", \"theta\"]",
    );
    let text = edit(
        &text,
        "parameterization = \"auto\"",
        "parameterization = \"reduced\"",
    );
    refused(
        "p.toml",
        &text,
        "solver.parameterization",
        "|\"reduced\"",
        "N_c = 2 and N_d = 2",
    );
}
