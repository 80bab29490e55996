//! One source for the example problems: each contact example in problems/ is checked against
//! its construction from the thesis's description, written here in Rust (the steps of every
//! file, to 1e-9: objects, poses, time steps, contact points and tangents), and the files that
//! a person reads first stay under 40 lines.

use std::f64::consts::PI;

use effopt::contact::problem::{ContactProblem, CostKind};
use effopt::io::{load_problem, Problem};
use nalgebra::{Point2, Vector2};

const TOL: f64 = 1e-9;

/// One step of a construction: the object's vertices (counter-clockwise), its pose, and the
/// contacts `(point, tangent)` in the object frame; `h = 1` throughout.
struct StepSpec {
    object: Vec<Point2<f64>>,
    pose: [f64; 3],
    contacts: Vec<(Point2<f64>, Vector2<f64>)>,
}

fn contact(path: &str) -> ContactProblem {
    match load_problem(path).unwrap_or_else(|e| panic!("{e}")) {
        Problem::Contact(p) => p,
        other => panic!("{path}: not a contact problem: {other:?}"),
    }
}

fn rot(a: f64, v: Vector2<f64>) -> Vector2<f64> {
    Vector2::new(a.cos() * v.x - a.sin() * v.y, a.sin() * v.x + a.cos() * v.y)
}

/// A regular `n`-gon of circumradius `r`, vertex `j` at the angle `a0 + 2 pi j / n`.
fn ngon(n: usize, r: f64, a0: f64) -> Vec<Point2<f64>> {
    (0..n)
        .map(|j| {
            let a = a0 + 2.0 * PI * j as f64 / n as f64;
            Point2::new(r * a.cos(), r * a.sin())
        })
        .collect()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOL
}

/// The file's steps equal the construction's.
fn assert_steps(path: &str, p: &ContactProblem, spec: &[StepSpec]) {
    assert_eq!(p.steps.len(), spec.len(), "{path}: step count");
    for (k, (s, e)) in p.steps.iter().zip(spec).enumerate() {
        let v = s.object.vertices();
        assert_eq!(v.len(), e.object.len(), "{path}: step {k}: vertices");
        for (a, b) in v.iter().zip(&e.object) {
            assert!((a - b).norm() <= TOL, "{path}: step {k}: vertex {a} vs {b}");
        }
        let pose = s.pose.to_array();
        for (a, b) in pose.iter().zip(e.pose) {
            assert!(
                close(*a, b),
                "{path}: step {k}: pose {pose:?} vs {:?}",
                e.pose
            );
        }
        if k > 0 {
            assert!(close(s.h, 1.0), "{path}: step {k}: h = {}", s.h);
        }
        assert_eq!(s.contacts.len(), e.contacts.len(), "{path}: step {k}");
        for (i, (c, (point, tangent))) in s.contacts.iter().zip(&e.contacts).enumerate() {
            assert!(
                (c.point_o - point).norm() <= TOL,
                "{path}: step {k}: contact {i}: point {} vs {point}",
                c.point_o
            );
            assert!(
                (c.tangent_o - tangent).norm() <= TOL,
                "{path}: step {k}: contact {i}: tangent {} vs {tangent}",
                c.tangent_o
            );
        }
    }
}

fn assert_effector(
    path: &str,
    p: &ContactProblem,
    start: [f64; 3],
    speed: Option<f64>,
    turn: Option<f64>,
) {
    let e = &p.effector;
    assert_eq!(e.start.to_array(), start, "{path}: start");
    assert!(e.fix_start, "{path}: fix_start");
    assert_eq!(e.max_speed, speed, "{path}: max_speed");
    assert_eq!(e.max_turn_rate, turn, "{path}: max_turn_rate");
}

fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2<f64>> {
    vec![
        Point2::new(x0, y0),
        Point2::new(x1, y0),
        Point2::new(x1, y1),
        Point2::new(x0, y1),
    ]
}

/// Sec. 2.5.1: the wall translates from x = 1 to 1.6; the contact is on the ray from the pivot
/// at 15 degrees below the horizontal, tangent down the wall.
fn cam(n_t: usize) -> Vec<StepSpec> {
    let alpha = 15f64.to_radians();
    (0..=n_t)
        .map(|k| {
            let x = 1.0 + 0.6 * k as f64 / n_t as f64;
            StepSpec {
                object: rectangle(0.0, -1.0, 0.5, 1.0),
                pose: [x, 0.0, 0.0],
                contacts: vec![(Point2::new(0.0, -x * alpha.tan()), Vector2::new(0.0, -1.0))],
            }
        })
        .collect()
}

#[test]
fn the_cams_are_the_thesis_cam_at_every_n_t() {
    for (path, n_t) in [
        ("problems/cam.toml", 10),
        ("problems/cam-20.toml", 20),
        ("problems/cam-40.toml", 40),
        ("problems/cam-80.toml", 80),
    ] {
        let p = contact(path);
        assert_steps(path, &p, &cam(n_t));
        assert_effector(path, &p, [0.0; 3], None, None);
        let d = p.effector.dofs;
        assert!(!d.x && !d.y && d.theta, "{path}: theta only");
        assert!(p.cost.is_empty() && p.obstacles.is_empty(), "{path}");
    }
}

#[test]
fn the_sample_cam_is_the_file_cam() {
    // One convention: `effopt::contact::samples::cam` is the problem of the cam files.
    for (path, n_t) in [("problems/cam.toml", 10), ("problems/cam-80.toml", 80)] {
        let file = contact(path);
        let sample = effopt::contact::samples::cam(n_t);
        let spec: Vec<StepSpec> = sample
            .steps
            .iter()
            .map(|s| StepSpec {
                object: s.object.vertices().to_vec(),
                pose: s.pose.to_array(),
                contacts: s
                    .contacts
                    .iter()
                    .map(|c| (c.point_o, c.tangent_o))
                    .collect(),
            })
            .collect();
        assert_steps(path, &file, &spec);
        assert_eq!(file.effector, sample.effector, "{path}");
        assert_eq!(file.name, sample.name, "{path}");
        assert!(sample.steps.iter().all(|s| s.h == 1.0));
        // The analytic spiral's end angle, as problems/README.md gives it.
        let end = effopt::contact::samples::cam_exact_theta(1.6);
        assert!((end - 1.754077).abs() < 1e-6, "{end}");
    }
}

#[test]
fn the_square_slide_is_sec_2_5_2() {
    let path = "problems/square-slide.toml";
    let p = contact(path);
    let spec: Vec<_> = (0..=20)
        .map(|k| {
            let u = k as f64 / 20.0;
            StepSpec {
                object: rectangle(-0.5, -0.5, 0.5, 0.5),
                pose: [0.0; 3],
                contacts: vec![
                    (Point2::new(0.5 - u, -0.5), Vector2::new(-1.0, 0.0)),
                    (Point2::new(-0.5, -0.5 + u), Vector2::new(0.0, 1.0)),
                ],
            }
        })
        .collect();
    assert_steps(path, &p, &spec);
    assert_effector(path, &p, [0.0; 3], Some(0.05), Some(0.05));
    assert!(matches!(p.cost[0].kind, CostKind::Proximity));
}

#[test]
fn the_box_is_tipped_about_its_corner() {
    for (path, speed) in [
        ("problems/box-tipping.toml", 1.0),
        ("problems/box-tipping-slow.toml", 0.25),
    ] {
        let p = contact(path);
        let spec: Vec<_> = (0..=20)
            .map(|k| {
                let a = -0.5 * PI * k as f64 / 20.0;
                // Rotation about the corner (1, 0) from the pose [0, 0, 0].
                let t = Vector2::new(1.0, 0.0) + rot(a, Vector2::new(-1.0, 0.0));
                StepSpec {
                    object: rectangle(0.0, 0.0, 1.0, 0.6),
                    pose: [t.x, t.y, a],
                    contacts: vec![(Point2::new(0.0, 0.3), Vector2::new(0.0, 1.0))],
                }
            })
            .collect();
        assert_steps(path, &p, &spec);
        assert_effector(path, &p, [0.0, 0.3, 0.0], Some(speed), None);
        assert_eq!(p.obstacles.len(), 1, "{path}: the table");
    }
}

#[test]
fn the_pickups_lift_the_disk_by_0_6() {
    let disk = ngon(24, 1.0, (-82.5f64).to_radians());
    // Edge 0's midpoint, its normal at -75 degrees; the tangent counter-clockwise.
    let point = Point2::from((disk[0].coords + disk[1].coords) / 2.0);
    let tangent = (disk[1] - disk[0]).normalize();
    let apothem = 7.5f64.to_radians().cos();
    let spec: Vec<_> = (0..=20)
        .map(|k| StepSpec {
            object: disk.clone(),
            pose: [0.0, apothem + 0.6 * k as f64 / 20.0, 0.0],
            contacts: vec![(point, tangent)],
        })
        .collect();
    for (path, obstacles) in [
        ("problems/pickup-1.toml", 1),
        ("problems/pickup-2.toml", 2),
        ("problems/pickup-3.toml", 1),
    ] {
        let p = contact(path);
        assert_steps(path, &p, &spec);
        assert_effector(path, &p, [-1.0, -0.6, 0.0], Some(0.1), Some(0.1));
        assert_eq!(p.obstacles.len(), obstacles, "{path}");
    }
}

#[test]
fn the_jar_lid_shrinks_with_contacts_at_two_vertices() {
    let spec: Vec<_> = (0..=20)
        .map(|k| {
            let r = 1.0 - 0.5 * k as f64 / 20.0;
            let lid = ngon(24, r, -0.5 * PI);
            // Vertices 21 (225 degrees) and 3 (315 degrees), tangents perpendicular to the
            // radius, along the boundary's direction of travel averaged over the two edges.
            let d0 = (lid[22] - lid[20]).normalize();
            let d1 = (lid[2] - lid[4]).normalize();
            StepSpec {
                contacts: vec![(lid[21], d0), (lid[3], d1)],
                object: lid,
                pose: [0.0; 3],
            }
        })
        .collect();
    for path in ["problems/jar-1.toml", "problems/jar-2.toml"] {
        let p = contact(path);
        assert_steps(path, &p, &spec);
        assert_effector(path, &p, [0.0; 3], Some(0.2), Some(0.1));
    }
}

#[test]
fn the_screwdriver_scoops_then_slides() {
    let shape = vec![
        Point2::new(0.0, 0.0),
        Point2::new(1.0, 0.0),
        Point2::new(1.0, 0.1),
        Point2::new(2.4, 0.0),
        Point2::new(2.4, 0.05),
        Point2::new(1.0, 0.2),
        Point2::new(1.0, 0.3),
        Point2::new(0.0, 0.3),
    ];
    let tip = Vector2::new(2.4, 0.0);
    let spec: Vec<_> = (0..=20)
        .map(|k| {
            let (g, contacts) = if k <= 12 {
                let u = k as f64 / 12.0;
                let b = -0.25 * PI * (1.0 - u);
                (
                    -10f64.to_radians() * u,
                    vec![
                        (Point2::origin(), Vector2::new(-b.cos(), -b.sin())),
                        (Point2::new(0.3 - 0.25 * u, 0.3), Vector2::new(-1.0, 0.0)),
                    ],
                )
            } else {
                (
                    -10f64.to_radians(),
                    vec![
                        (Point2::origin(), Vector2::new(-1.0, 0.0)),
                        (Point2::new(0.05, 0.3), Vector2::new(-1.0, 0.0)),
                    ],
                )
            };
            // The screwdriver pivots about its tip.
            let t = tip - rot(g, tip);
            StepSpec {
                object: shape.clone(),
                pose: [t.x, t.y, g],
                contacts,
            }
        })
        .collect();
    let path = "problems/screwdriver.toml";
    let p = contact(path);
    assert_steps(path, &p, &spec);
    assert_effector(path, &p, [0.0; 3], Some(0.12), Some(0.05));
}

#[test]
fn the_examples_a_person_reads_first_are_short() {
    for path in [
        "problems/box-tipping.toml",
        "problems/box-tipping-slow.toml",
        "problems/cam.toml",
        "problems/cam-20.toml",
        "problems/cam-40.toml",
        "problems/cam-80.toml",
        "problems/pickup-1.toml",
        "problems/pickup-2.toml",
        "problems/pickup-3.toml",
        "problems/square-slide.toml",
    ] {
        let text = std::fs::read_to_string(path).unwrap();
        let lines = text.lines().count();
        assert!(lines < 40, "{path}: {lines} lines");
        assert!(text.contains("[motion]"), "{path}: in the motion shorthand");
        assert!(
            text.contains("Sec. 2") || text.contains("Chapter 2"),
            "{path}: cites the thesis"
        );
    }
}
