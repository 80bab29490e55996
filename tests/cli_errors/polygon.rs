//! Polygon validity, for objects, obstacles and grasp objects alike: at least three
//! vertices, no repeated vertex (including a first vertex repeated to close the ring), non-zero
//! area and no self-intersection; the message points at the polygon or the offending vertex.

use crate::{contact, grasp, refused};

#[test]
fn polygon_with_two_vertices() {
    let text = contact(
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]",
        "object = [[0.0, 0.0], [3.0, 0.0]]",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].object",
        "object = |[[",
        "2 vertices",
    );
}

#[test]
fn polygon_with_a_repeated_vertex() {
    let text = contact(
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "[[5.0, 0.0], [6.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon[2]",
        "[6.0, 0.0], |[6.0, 0.0]",
        "repeats vertex 1",
    );
}

#[test]
fn polygon_closed_by_repeating_the_first_vertex() {
    let text = contact(
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0], [5.0, 0.0]]",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon[3]",
        "[5.5, 1.0], |[5.0, 0.0]",
        "repeats vertex 0",
    );
}

#[test]
fn polygon_with_zero_area() {
    let text = contact(
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "[[5.0, 0.0], [6.0, 0.0], [7.0, 0.0]]",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon",
        "|[[5.0, 0.0]",
        "zero area",
    );
}

#[test]
fn self_intersecting_polygon() {
    let text = contact(
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]",
        "object = [[0.0, 0.0], [3.0, 3.0], [3.0, 0.0], [0.0, 3.0]]",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].object",
        "object = |[[",
        "not simple",
    );
}

#[test]
fn grasp_polygon_with_two_vertices() {
    let text = grasp(
        "[[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]]",
        "[[0.0, 0.0], [0.0, 2.0]]",
    );
    refused(
        "g.toml",
        &text,
        "objects[0].polygon",
        "polygon = |[[",
        "2 vertices",
    );
}
