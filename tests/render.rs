//! Figures rendered to PNG with resvg and checked pixel by pixel; the effector profile checked
//! against the object on the test problems.

#[path = "render_fixtures/mod.rs"]
mod fixtures;

use effopt::render::{
    check_jaws, check_profile, contact_effector_figure, contact_motion_figure,
    contact_world_figure, effector_profile, grasp_figure, Figure, FigureOptions, Profile,
    ProfileOptions, Region,
};
use nalgebra::{Point2, Vector2};

use fixtures::raster::*;

const WIDTH: u32 = 640;

fn rasterize(fig: &Figure, dir: &std::path::Path, name: &str) -> Raster {
    rasterize_at(fig, dir, name, WIDTH)
}

#[test]
fn cam_world_figure_shows_object_obstacle_and_contacts() {
    let dir = tempfile::tempdir().unwrap();
    let (problem, motion) = fixtures::cam();
    let fig = contact_world_figure(&problem, &motion, &FigureOptions::default()).unwrap();
    assert!(
        fig.svg.contains("cam-like rotating wall"),
        "the problem's name is shown"
    );
    assert!(fig.svg.contains("class=\"legend\""));
    let r = rasterize(&fig, dir.path(), "cam_world");
    let last = problem.steps.last().unwrap();
    // Inside the last (bluest) wall snapshot, away from contacts and arrows.
    let inside = last.pose.transform_point(&Point2::new(0.2, 1.5));
    assert!(
        is_bluish(at(&r, &fig, 0, inside)),
        "{:?}",
        at(&r, &fig, 0, inside)
    );
    // Outside every snapshot: white background.
    assert_eq!(at(&r, &fig, 0, Point2::new(1.2, -2.3)), [255, 255, 255]);
    assert!(is_grey(at(&r, &fig, 0, Point2::new(2.4, 0.0))), "obstacle");
    let k = problem.steps.len() - 1;
    let contact = last.pose.transform_point(&last.contacts[0].point_o);
    assert!(
        is_orange(at(&r, &fig, 0, contact)),
        "contact point of step {k}"
    );
}

#[test]
fn cam_effector_figure_shows_grey_snapshots_and_surface() {
    let dir = tempfile::tempdir().unwrap();
    let (problem, motion) = fixtures::cam();
    let (profile, _) = effector_profile(&problem, &motion, &ProfileOptions::default()).unwrap();
    let fig = contact_effector_figure(&problem, &motion, Some(&profile), &FigureOptions::default())
        .unwrap();
    let r = rasterize(&fig, dir.path(), "cam_effector");
    let k = 3;
    let step = &problem.steps[k];
    let e_pose = motion.effector[k].inverse().compose(&step.pose);
    let inside = e_pose.transform_point(&Point2::new(0.3, 1.6));
    assert!(
        is_grey(at(&r, &fig, 0, inside)),
        "{:?}",
        at(&r, &fig, 0, inside)
    );
    assert!(is_orange(at(&r, &fig, 0, motion.surfaces[0][k])));
    // The profile (light orange) fills the disk side of the surface.
    let backing =
        motion.surfaces[0][k] + (Point2::new(0.5, 0.0) - motion.surfaces[0][k]).normalize() * 0.1;
    let c = at(&r, &fig, 0, backing);
    assert!(c[0] > 230 && c[2] < 200, "profile fill {c:?}");
}

#[test]
fn square_slide_figures_render() {
    let dir = tempfile::tempdir().unwrap();
    let (problem, motion) = fixtures::square_slide();
    let opts = FigureOptions::default();
    let world = contact_world_figure(&problem, &motion, &opts).unwrap();
    let r = rasterize(&world, dir.path(), "square_world");
    assert!(is_bluish(at(&r, &world, 0, Point2::new(0.6, 0.6))));
    let (profile, _) = effector_profile(&problem, &motion, &ProfileOptions::default()).unwrap();
    let eff = contact_effector_figure(&problem, &motion, Some(&profile), &opts).unwrap();
    let r = rasterize(&eff, dir.path(), "square_effector");
    let centre_e = motion.effector[0].inverse_transform_point(&Point2::new(0.6, 0.6));
    assert!(is_grey(at(&r, &eff, 0, centre_e)));
    // Same input, same bytes.
    assert_eq!(
        contact_world_figure(&problem, &motion, &opts).unwrap().svg,
        world.svg
    );
}

#[test]
fn motion_figure_is_plain_smil_and_shows_step_zero() {
    let dir = tempfile::tempdir().unwrap();
    for (name, (problem, motion)) in [
        ("cam", fixtures::cam()),
        ("square", fixtures::square_slide()),
    ] {
        let fig =
            contact_motion_figure(&problem, &motion, None, &FigureOptions::default()).unwrap();
        let n = problem.steps.len();
        let doc = roxmltree::Document::parse(&fig.svg).unwrap();
        assert!(!fig.svg.contains("<script"));
        let anims: Vec<_> = doc
            .descendants()
            .filter(|e| e.has_tag_name("animate") || e.has_tag_name("animateTransform"))
            .collect();
        assert_eq!(
            anims.len(),
            n + 2,
            "{name}: one opacity per step, translate and rotate"
        );
        for a in &anims {
            let values = a.attribute("values").unwrap().split(';').count();
            let times: Vec<f64> = a
                .attribute("keyTimes")
                .unwrap()
                .split(';')
                .map(|t| t.parse().unwrap())
                .collect();
            assert_eq!(values, n);
            assert_eq!(times.len(), n);
            assert_eq!(times[0], 0.0);
            assert!(times.windows(2).all(|w| w[0] < w[1]) && times[n - 1] < 1.0);
            assert_eq!(a.attribute("calcMode"), Some("discrete"));
            assert_eq!(a.attribute("repeatCount"), Some("indefinite"));
        }
        // resvg draws the static state: step 0.
        let r = rasterize(&fig, dir.path(), &format!("{name}_motion"));
        let s0 = &problem.steps[0];
        let c = s0.object.centroid();
        let inside = s0.pose.transform_point(&Point2::new(c.x + 0.1, c.y + 0.13));
        assert!(
            is_bluish(at(&r, &fig, 0, inside)),
            "{name}: object at step 0"
        );
        // The effector group is posed at E[0]: a surface vertex away from contacts is orange.
        let i = motion.surfaces.len() - 1;
        let p = motion.effector[0].transform_point(&motion.surfaces[i][n / 2]);
        assert!(
            is_orange(at(&r, &fig, 0, p)),
            "{name}: surface at E[0], {:?}",
            at(&r, &fig, 0, p)
        );
    }
}

#[test]
fn grasp_figure_shows_objects_jaws_and_sweeps() {
    let dir = tempfile::tempdir().unwrap();
    let (problem, design) = fixtures::two_object_grasp();
    let fig = grasp_figure(&problem, &design, 0, &FigureOptions::default()).unwrap();
    assert_eq!(fig.panels.len(), 4, "two objects, two jaw frames");
    assert!(fig.svg.contains("two-object grasp"));
    let r = rasterize(&fig, dir.path(), "grasp");
    for (o, g) in design.grasps.iter().enumerate() {
        let half = 0.5 * g.opening;
        assert!(
            is_bluish(at(&r, &fig, o, Point2::new(0.1, 0.1))),
            "object {o}"
        );
        assert!(
            is_red(at(&r, &fig, o, Point2::new(-half - 0.15, 0.6))),
            "jaw 0 beside object {o}"
        );
        assert!(
            is_orange(at(&r, &fig, o, Point2::new(half + 0.15, 0.6))),
            "jaw 1 beside object {o}"
        );
        // Jaw 0 frame (panel 2): the object sits at +gamma/2 and is swept towards +x.
        assert!(is_bluish(at(&r, &fig, 2, Point2::new(half + 0.1, 0.1))));
        assert!(
            is_bluish(at(&r, &fig, 2, Point2::new(half + 2.0, 0.1))),
            "sweep of {o} in E0"
        );
        assert!(
            is_bluish(at(&r, &fig, 3, Point2::new(-half - 2.0, 0.1))),
            "sweep of {o} in E1"
        );
    }
    assert!(is_red(at(&r, &fig, 2, Point2::new(-0.15, -0.6))));
    assert!(is_orange(at(&r, &fig, 3, Point2::new(0.15, -0.6))));
    // Nothing swept beside the objects' band.
    assert_eq!(at(&r, &fig, 2, Point2::new(1.0, -0.7)), [255, 255, 255]);
}

#[test]
fn profiles_of_test_problems_touch_contacts_without_penetrating() {
    for (problem, motion) in [fixtures::cam(), fixtures::square_slide()] {
        let (profile, report) =
            effector_profile(&problem, &motion, &ProfileOptions::default()).unwrap();
        assert!(report.passed(), "{:?}: {report}", problem.name);
        assert!(report.min_signed_distance > -report.tolerance);
        assert!(profile.area() > 0.0);
        // Independently of the report: no point deep inside any snapshot lies in the profile.
        for k in 0..problem.steps.len() {
            let step = &problem.steps[k];
            let e = motion.effector[k].inverse().compose(&step.pose);
            let (lo, hi) = step.object.bounds();
            for a in 1..20 {
                for b in 1..20 {
                    let q = Point2::new(
                        lo.x + (hi.x - lo.x) * a as f64 / 20.0,
                        lo.y + (hi.y - lo.y) * b as f64 / 20.0,
                    );
                    assert!(!profile.contains(&e.transform_point(&q)), "step {k}");
                }
            }
        }
    }
}

#[test]
fn separated_surfaces_are_joined_by_a_sleeve() {
    let (problem, motion) = fixtures::bar_pinch();
    let (profile, report) =
        effector_profile(&problem, &motion, &ProfileOptions::default()).unwrap();
    assert_eq!(report.pieces, 1, "{report}");
    assert_eq!(
        profile.regions[0].holes.len(),
        1,
        "the bar is a hole of the sleeve"
    );
    // The report says so, in its line too: a sleeve holds the object in the plane.
    assert_eq!(report.holes, 1, "{report}");
    assert!(
        report
            .to_string()
            .contains("encloses the object in 1 hole(s)"),
        "{report}"
    );
    assert!(!profile.contains(&Point2::new(1.5, 0.1)));
    assert!(
        profile.contains(&Point2::new(0.0, -0.05)) && profile.contains(&Point2::new(0.0, 0.25))
    );
}

#[test]
fn profile_checks_can_fail() {
    let (problem, motion) = fixtures::square_slide();
    let (profile, report) =
        effector_profile(&problem, &motion, &ProfileOptions::default()).unwrap();
    let tol = report.tolerance;
    // Shifted into the square (in the object's frame direction +x+y): penetrates.
    let e = motion.effector[0];
    let shift = e.inverse_transform_vector(&Vector2::new(0.05, 0.05));
    let moved = Profile {
        regions: profile
            .regions
            .iter()
            .map(|r| Region {
                outer: r.outer.iter().map(|p| p + shift).collect(),
                holes: r
                    .holes
                    .iter()
                    .map(|h| h.iter().map(|p| p + shift).collect())
                    .collect(),
            })
            .collect(),
    };
    let bad = check_profile(&problem, &motion, &moved, tol, 8).unwrap();
    assert!(!bad.no_penetration, "{bad}");
    assert!(!bad.touches_all_contacts);
    // Far away: no penetration, but misses the contacts.
    let far = Profile {
        regions: vec![Region {
            outer: fixtures::rect(5.0, 5.0, 6.0, 6.0),
            holes: Vec::new(),
        }],
    };
    let rep = check_profile(&problem, &motion, &far, tol, 8).unwrap();
    assert!(rep.no_penetration && !rep.touches_all_contacts, "{rep}");
    // A thin plate that crosses the square with no vertex inside it penetrates.
    let e_sq: Vec<_> = fixtures::rect(-1.0, 0.45, 2.0, 0.55)
        .iter()
        .map(|p| e.inverse_transform_point(p))
        .collect();
    let plate = Profile {
        regions: vec![Region {
            outer: e_sq,
            holes: Vec::new(),
        }],
    };
    assert!(
        !check_profile(&problem, &motion, &plate, tol, 8)
            .unwrap()
            .no_penetration
    );
}

#[test]
fn jaws_clear_the_swept_objects_and_touch_their_contacts() {
    let (problem, design) = fixtures::two_object_grasp();
    let [r0, r1] = check_jaws(&problem, &design, None, 8).unwrap();
    assert!(r0.passed() && r1.passed(), "{r0}\n{r1}");
    // Jaw 0 reaching past its face into the objects penetrates their sweeps.
    let mut deep = design.clone();
    deep.jaws[0] = fixtures::rect(-0.3, -0.8, 0.1, 0.8);
    let [bad, _] = check_jaws(&problem, &deep, None, 8).unwrap();
    assert!(!bad.no_penetration, "{bad}");
    // Jaw 1 set back from its face misses its contacts but penetrates nothing.
    let mut short = design.clone();
    short.jaws[1] = fixtures::rect(0.05, -0.8, 0.3, 0.8);
    let [_, gap] = check_jaws(&problem, &short, None, 8).unwrap();
    assert!(gap.no_penetration && !gap.touches_all_contacts, "{gap}");
    assert!((gap.max_contact_gap - 0.05).abs() < 1e-9);
}

#[test]
fn figure_file_sets_are_named_and_complete() {
    let (problem, motion) = fixtures::cam();
    let files =
        effopt::render::contact_figure_files(&problem, &motion, None, &FigureOptions::default())
            .unwrap();
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["world.svg", "effector.svg", "motion.svg"]);
    let (gp, design) = fixtures::two_object_grasp();
    let files = effopt::render::grasp_figure_files(
        &gp,
        &[design.clone(), design],
        &FigureOptions::default(),
    )
    .unwrap();
    assert_eq!(files.len(), 2);
    assert_eq!(files[1].0, "grasp-2.svg");
    assert!(files[1].1.contains("solution 2"));
    // A design with the wrong number of grasps is refused.
    let (gp, mut bad) = fixtures::two_object_grasp();
    bad.grasps.pop();
    assert!(grasp_figure(&gp, &bad, 0, &FigureOptions::default()).is_err());
}

#[test]
fn motion_from_solution_file_matches_and_mismatches_are_refused() {
    let (problem, motion) = fixtures::square_slide();
    // The motion written as solution.json writes it (poses and points as arrays), read back.
    let effector: Vec<[f64; 3]> = motion.effector.iter().map(|p| p.to_array()).collect();
    let surfaces: Vec<Vec<[f64; 2]>> = motion
        .surfaces
        .iter()
        .map(|s| s.iter().map(|p| [p.x, p.y]).collect())
        .collect();
    let path_length: Vec<Vec<f64>> = surfaces.iter().map(|s| vec![0.0; s.len() - 1]).collect();
    let text = serde_json::json!({
        "kind": "contact", "status": "solved", "objective": 0.0, "iterations": 0,
        "seconds": 0.0, "max_violation": 0.0, "effector": effector,
        "path_length": path_length, "surfaces": surfaces,
    })
    .to_string();
    let solution: effopt::contact::ContactSolution = serde_json::from_str(&text).unwrap();
    let again = effopt::render::ContactMotion::from_solution(&solution);
    assert_eq!(again, motion);
    let mut short = again.clone();
    short.surfaces[1].pop();
    assert!(contact_world_figure(&problem, &short, &FigureOptions::default()).is_err());
    assert!(effector_profile(&problem, &short, &ProfileOptions::default()).is_err());
    let mut nan = again.clone();
    nan.effector[2].theta = f64::NAN;
    assert!(contact_motion_figure(&problem, &nan, None, &FigureOptions::default()).is_err());
}
