//! Every example in problems/ rendered: contact problems with a still effector at the start pose
//! (or the file's initial guess), grasp problems with a synthesized design (each object centred
//! between flat jaws). Solutions are not needed to test the drawing; the CLI renders real ones.

#[path = "render_fixtures/mod.rs"]
mod fixtures;

use effopt::geometry::Pose;
use effopt::io::{load_problem, Problem};
use effopt::render::geom::{boundary_distance, bounds_of, winds_around};
use effopt::render::{
    contact_effector_figure, contact_motion_figure, contact_world_figure, grasp_figure,
    ContactMotion, Figure, FigureOptions, GraspDesign, ObjectGrasp,
};
use fixtures::raster::*;
use nalgebra::Point2;

const WIDTH: u32 = 360;

/// True when some point well inside `poly` (panel frame) has a pixel colour passing `pred`.
fn some_inside(
    r: &Raster,
    fig: &Figure,
    panel: usize,
    poly: &[Point2<f64>],
    pred: fn([u8; 3]) -> bool,
) -> bool {
    let (lo, hi) = bounds_of(poly.iter()).unwrap();
    let margin = 0.05 * (hi - lo).norm();
    (1..16)
        .flat_map(|a| (1..16).map(move |b| (a, b)))
        .map(|(a, b)| {
            Point2::new(
                lo.x + (hi.x - lo.x) * a as f64 / 16.0,
                lo.y + (hi.y - lo.y) * b as f64 / 16.0,
            )
        })
        .filter(|p| winds_around(poly, p) && boundary_distance(poly, p) > margin)
        .any(|p| pred(at(r, fig, panel, p)))
}

fn examples() -> Vec<(String, Problem)> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        // cam-20/40/80 are cam.toml with more steps: nothing new to draw, and slow in debug.
        .filter(|p| !p.file_stem().unwrap().to_string_lossy().starts_with("cam-"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let problem = load_problem(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, problem)
        })
        .collect()
}

#[test]
fn every_contact_example_renders() {
    let dir = tempfile::tempdir().unwrap();
    let opts = FigureOptions::default();
    let mut count = 0;
    for (name, problem) in examples() {
        let Problem::Contact(problem) = problem else {
            continue;
        };
        count += 1;
        let n = problem.steps.len();
        let poses = problem
            .solver
            .initial_guess
            .clone()
            .unwrap_or_else(|| vec![problem.effector.start; n]);
        let motion = ContactMotion::from_effector(&problem, poses).unwrap();
        let last = &problem.steps[n - 1];
        let world_poly: Vec<_> = last
            .object
            .vertices()
            .iter()
            .map(|v| last.pose.transform_point(v))
            .collect();
        let fig = contact_world_figure(&problem, &motion, &opts).unwrap();
        if let Some(title) = &problem.name {
            assert!(fig.svg.contains(title.as_str()), "{name}: title");
        }
        let r = rasterize_at(&fig, dir.path(), &format!("{name}-world"), WIDTH);
        assert!(
            some_inside(&r, &fig, 0, &world_poly, is_bluish),
            "{name}: last snapshot is blue"
        );

        let fig = contact_effector_figure(&problem, &motion, None, &opts).unwrap();
        let r = rasterize_at(&fig, dir.path(), &format!("{name}-effector"), WIDTH);
        let e_pose: Pose = motion.effector[n - 1].inverse().compose(&last.pose);
        let e_poly: Vec<_> = last
            .object
            .vertices()
            .iter()
            .map(|v| e_pose.transform_point(v))
            .collect();
        assert!(
            some_inside(&r, &fig, 0, &e_poly, is_grey),
            "{name}: grey snapshot"
        );

        let fig = contact_motion_figure(&problem, &motion, None, &opts).unwrap();
        let r = rasterize_at(&fig, dir.path(), &format!("{name}-motion"), WIDTH);
        let first = &problem.steps[0];
        let poly0: Vec<_> = first
            .object
            .vertices()
            .iter()
            .map(|v| first.pose.transform_point(v))
            .collect();
        assert!(
            some_inside(&r, &fig, 0, &poly0, is_bluish),
            "{name}: step 0 shown"
        );
    }
    assert!(count >= 5, "the contact examples were found");
}

#[test]
fn every_grasp_example_renders() {
    let dir = tempfile::tempdir().unwrap();
    let mut count = 0;
    for (name, problem) in examples() {
        let Problem::Grasp(problem) = problem else {
            continue;
        };
        count += 1;
        // Each object centred on its x extent between two plates as tall as the tallest object.
        let mut height: f64 = 0.0;
        let grasps: Vec<ObjectGrasp> = problem
            .objects
            .iter()
            .map(|o| {
                let (lo, hi) = o.object.polygon.bounds();
                height = height.max(hi.y - lo.y);
                ObjectGrasp {
                    effector: o.pose.compose(&Pose::new(0.5 * (lo.x + hi.x), 0.0, 0.0)),
                    opening: hi.x - lo.x,
                    t: o.object.contacts.iter().map(|c| c.t).collect(),
                }
            })
            .collect();
        let h = height;
        let design = GraspDesign {
            cost: None,
            grasps,
            jaws: [
                fixtures::rect(-0.2 * h, -0.6 * h, 0.0, 0.6 * h),
                fixtures::rect(0.0, -0.6 * h, 0.2 * h, 0.6 * h),
            ],
        };
        let fig = grasp_figure(&problem, &design, 0, &FigureOptions::default()).unwrap();
        assert_eq!(fig.panels.len(), problem.objects.len() + 2);
        // The legend names every object's shade (up to five), none skipped.
        let n = problem.objects.len();
        if n <= 5 {
            for o in 0..n {
                assert!(
                    fig.svg.contains(&format!(">object {o}<")),
                    "{name}: legend object {o}"
                );
            }
        } else {
            assert!(fig.svg.contains(">object 0 (first)<"), "{name}");
            assert!(
                fig.svg.contains(&format!(">object {} (last)<", n - 1)),
                "{name}"
            );
        }
        let r = rasterize_at(&fig, dir.path(), &format!("{name}-grasp"), 3 * WIDTH);
        for (o, (obj, g)) in problem.objects.iter().zip(&design.grasps).enumerate() {
            let pose = g.effector.inverse().compose(&obj.pose);
            let poly: Vec<_> = obj
                .object
                .polygon
                .vertices()
                .iter()
                .map(|v| pose.transform_point(v))
                .collect();
            assert!(
                some_inside(&r, &fig, o, &poly, is_bluish),
                "{name}: object {o}"
            );
        }
    }
    assert!(count >= 1, "the grasp examples were found");
}
