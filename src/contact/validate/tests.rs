use std::sync::Arc;

use nalgebra::{Point2, Vector2};

use crate::contact::{Contact, ContactProblem, DofSet, EffectorSpec, SolverSpec, Step};
use crate::geometry::{Polygon, Pose};
use crate::io::{parse_str, Format, LoadError, Problem};

/// A unit square translating along x, touched at the middle of its left edge.
fn square_slide() -> ContactProblem {
    let square = Arc::new(
        Polygon::new(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(1.0, 1.0),
            Point2::new(0.0, 1.0),
        ])
        .unwrap(),
    );
    let steps = (0..3)
        .map(|k| Step {
            object: square.clone(),
            pose: Pose::new(0.1 * k as f64, 0.0, 0.0),
            h: 1.0,
            contacts: vec![Contact {
                point_o: Point2::new(0.0, 0.5),
                tangent_o: Vector2::new(0.0, 1.0),
            }],
        })
        .collect();
    ContactProblem {
        name: None,
        effector: EffectorSpec {
            dofs: DofSet {
                x: true,
                y: true,
                theta: true,
            },
            start: Pose::identity(),
            fix_start: false,
            max_speed: None,
            max_turn_rate: None,
        },
        steps,
        obstacles: vec![],
        cost: vec![],
        solver: SolverSpec::default(),
    }
}

/// The same problem as a file, with `extra` effector and solver lines and step 1's point.
fn file(effector: &str, solver: &str, point: &str, pose1: &str) -> String {
    let step = |k: usize, pose: &str, point: &str| {
        format!(
            "[[steps]]\n{}pose = {pose}\ncontacts = [{{ point = {point}, tangent = [0.0, 1.0] }}]\n",
            if k == 0 {
                "object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n"
            } else {
                ""
            }
        )
    };
    format!(
        "kind = \"contact\"\n[effector]\ndofs = [\"x\", \"y\", \"theta\"]\nfix_start = false\n\
         {effector}\n[solver]\n{solver}\n{}{}{}",
        step(0, "[0.0, 0.0, 0.0]", "[0.0, 0.5]"),
        step(1, pose1, point),
        step(2, "[0.2, 0.0, 0.0]", "[0.0, 0.5]"),
    )
}

/// The loader's message without the file name and location.
fn loader_message(text: &str) -> String {
    match parse_str(text, Format::Toml, "p.toml".as_ref()) {
        Err(LoadError::Invalid {
            field,
            problem,
            expected,
            ..
        }) => format!("{field}: {problem}; expected {expected}"),
        other => panic!("the loader refuses the file: {other:?}"),
    }
}

#[test]
fn the_file_form_of_the_problem_loads_to_the_same_problem() {
    let text = file("", "", "[0.0, 0.5]", "[0.1, 0.0, 0.0]");
    let Ok(Problem::Contact(p)) = parse_str(&text, Format::Toml, "p.toml".as_ref()) else {
        panic!("a contact problem");
    };
    assert_eq!(p.steps.len(), 3);
    assert_eq!(square_slide().validate(), Ok(()));
}

#[test]
fn each_fault_is_refused_with_the_loaders_message() {
    let mut off = square_slide();
    off.steps[1].contacts[0].point_o = Point2::new(0.2, 0.5);
    let mut speed = square_slide();
    speed.effector.max_speed = Some(-1.0);
    let mut iterations = square_slide();
    iterations.solver.max_iterations = 0;
    let mut pose = square_slide();
    pose.steps[1].pose.y = f64::NAN;
    let cases = [
        (off, file("", "", "[0.2, 0.5]", "[0.1, 0.0, 0.0]")),
        (
            speed,
            file("max_speed = -1.0", "", "[0.0, 0.5]", "[0.1, 0.0, 0.0]"),
        ),
        (
            iterations,
            file("", "max_iterations = 0", "[0.0, 0.5]", "[0.1, 0.0, 0.0]"),
        ),
        (pose, file("", "", "[0.0, 0.5]", "[0.1, nan, 0.0]")),
    ];
    for (problem, text) in cases {
        let e = problem.validate().unwrap_err();
        let loader = loader_message(&text);
        assert_eq!(e.to_string(), loader);
        let solve = crate::contact::solve(&problem, &Default::default(), None).unwrap_err();
        assert_eq!(
            solve.to_string(),
            format!("invalid contact problem: {loader}")
        );
    }
}
