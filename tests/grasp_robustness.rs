//! The gripper robustness Monte Carlo (`effopt::grasp::robustness`) on designs with a known
//! answer, the closing simulation against a brute-force scan, determinism by seed across
//! thread counts, and the figure rendered with resvg.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use effopt::grasp::problem::GraspProblem;
use effopt::grasp::robustness::closing::close_jaw;
use effopt::grasp::robustness::{
    robustness, Perturbation, RobustnessError, RobustnessReport, RobustnessSettings,
};
use effopt::grasp::solution::GripperSolution;
use effopt::io::{parse_str, Format, Problem};
use nalgebra::Point2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 2 x 2 square; jaw 0 contact on the left face (edge 3), jaw 1 on the right (edge 1).
fn square_problem(t0: f64, t1: f64) -> GraspProblem {
    let text = format!(
        r#"kind = "grasp"
friction = 0.3
preload = 1.0
torque_robust = false
wrench = [0.0, 0.0, 0.0]
cost = "compact"
cost_weight = 1.0
restarts = 1
keep = 1
seed = 1

[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
pose = [0.0, 0.0, 0.0]
contacts = [{{ edge = 3, jaw = 0, t = {t0} }}, {{ edge = 1, jaw = 1, t = {t1} }}]
"#
    );
    match parse_str(&text, Format::Toml, Path::new("square.toml")).unwrap() {
        Problem::Grasp(p) => p,
        _ => panic!("not a grasp problem"),
    }
}

fn design(effector: [f64; 3], t: [f64; 2], jaws: serde_json::Value) -> GripperSolution {
    serde_json::from_value(serde_json::json!({
        "run": 0, "cost": 1.0, "status": "solved", "complete": true,
        "termination": {"ipopt": "Solve_Succeeded", "rule": "tolerance"},
        "residuals": {"primal": 0.0, "dual": 0.0, "complementarity": 0.0},
        "iterations": 1, "max_violation": 0.0,
        "grasps": [{"effector": effector, "opening": 2.0, "t": t, "quality": 1.0}],
        "jaws": jaws,
    }))
    .unwrap()
}

/// The square held on the middles of two opposite faces by two flat blocks.
fn faces_design() -> GripperSolution {
    design(
        [0.0, 0.0, 0.0],
        [0.5, 0.5],
        serde_json::json!([
            [[-0.5, -0.2], [0.0, -0.2], [0.0, 0.2], [-0.5, 0.2]],
            [[0.0, -0.2], [0.5, -0.2], [0.5, 0.2], [0.0, 0.2]]
        ]),
    )
}

fn run(
    problem: &GraspProblem,
    design: &GripperSolution,
    perturbation: Perturbation,
    samples: usize,
    seed: u64,
    threads: usize,
) -> RobustnessReport {
    let settings = RobustnessSettings {
        perturbation,
        ..RobustnessSettings::default()
    };
    robustness(
        problem,
        design,
        &settings,
        samples,
        seed,
        threads,
        &AtomicBool::new(false),
    )
    .unwrap()
}

#[test]
fn a_square_held_on_opposite_faces_survives_small_pose_noise() {
    let problem = square_problem(0.5, 0.5);
    let p = Perturbation {
        position: 0.005,
        rotation: 0.005,
        ..Perturbation::none()
    };
    let r = run(&problem, &faces_design(), p, 500, 7, 2);
    let o = &r.objects[0];
    assert_eq!(o.nominal, effopt::grasp::robustness::FailureMode::Success);
    assert_eq!(o.success.successes, 500, "{o:?}");
    assert_eq!(r.all_objects.probability, 1.0);
    let q = o.quality.unwrap();
    assert!(q.min > 0.0 && q.max.is_finite());
    // Large sideways noise carries the faces past the narrow jaws' ends: no longer 1.0.
    let wide = Perturbation {
        position: 0.2,
        ..Perturbation::none()
    };
    let r = run(&problem, &faces_design(), wide, 200, 7, 2);
    assert!(r.objects[0].success.probability < 0.9, "{:?}", r.objects[0]);
}

#[test]
fn a_contact_exactly_at_a_corner_succeeds_about_half_the_time() {
    // Jaw 0 contact at the bottom-left corner (edge 3 at t = 1), touched by a wedge's tip;
    // jaw 1 a block on the right face near its bottom (t = 0.1: the line between the two
    // contacts lies inside both friction cones).
    let problem = square_problem(1.0, 0.1);
    let d = design(
        [0.0, -1.0, 0.0],
        [1.0, 0.1],
        serde_json::json!([
            [[0.0, 0.0], [-0.5, -0.5], [-0.5, 0.5]],
            [[0.0, 0.1], [0.5, 0.1], [0.5, 0.3], [0.0, 0.3]]
        ]),
    );
    let p = Perturbation {
        shape: 0.01,
        ..Perturbation::none()
    };
    let r = run(&problem, &d, p, 2000, 11, 2);
    let o = &r.objects[0];
    assert_eq!(o.nominal, effopt::grasp::robustness::FailureMode::Success);
    let s = o.success.probability;
    assert!((0.4..=0.6).contains(&s), "success {s}: {o:?}");
    // The failures are the corner meeting the wedge's side: a wrong contact.
    assert!(
        o.failures.wrong_contact > o.failures.contact_missed,
        "{o:?}"
    );
    assert!(o.success.wilson95[0] < s && s < o.success.wilson95[1]);
}

#[test]
fn the_report_is_the_same_for_a_seed_whatever_the_thread_count() {
    let problem = square_problem(0.5, 0.5);
    let p = Perturbation {
        position: 0.05,
        rotation: 0.05,
        ..Perturbation::default()
    };
    let one = run(&problem, &faces_design(), p, 300, 5, 1);
    let three = run(&problem, &faces_design(), p, 300, 5, 3);
    assert_eq!(one, three);
    let other = run(&problem, &faces_design(), p, 300, 6, 3);
    assert_ne!(
        one.objects[0].failing_first_touches,
        other.objects[0].failing_first_touches
    );
}

#[test]
fn sample_counts_that_cannot_fit_are_refused_up_front() {
    let problem = square_problem(0.5, 0.5);
    let err = robustness(
        &problem,
        &faces_design(),
        &RobustnessSettings::default(),
        usize::MAX / 2,
        1,
        1,
        &AtomicBool::new(false),
    )
    .unwrap_err();
    assert!(
        matches!(err, RobustnessError::TooManySamples { .. }),
        "{err}"
    );
}

#[test]
fn a_stop_request_reports_no_samples_done() {
    let problem = square_problem(0.5, 0.5);
    let r = robustness(
        &problem,
        &faces_design(),
        &RobustnessSettings::default(),
        1000,
        1,
        2,
        &AtomicBool::new(true),
    )
    .unwrap();
    assert!(r.stopped);
    assert_eq!(r.samples, 0);
}

/// Whether the jaw moved by `tau` along +x overlaps the object: an edge of one crosses an
/// edge of the other, or a vertex of one lies inside the other (plain crossing-number test).
fn overlaps(object: &[Point2<f64>], jaw: &[Point2<f64>], tau: f64) -> bool {
    let moved: Vec<Point2<f64>> = jaw.iter().map(|p| Point2::new(p.x + tau, p.y)).collect();
    let inside = |poly: &[Point2<f64>], p: &Point2<f64>| {
        let mut c = false;
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (b.x - a.x) * (p.y - a.y) / (b.y - a.y) {
                c = !c;
            }
        }
        c
    };
    let edges = |poly: &[Point2<f64>]| -> Vec<(Point2<f64>, Point2<f64>)> {
        (0..poly.len())
            .map(|i| (poly[i], poly[(i + 1) % poly.len()]))
            .collect()
    };
    edges(object).iter().any(|(a, b)| {
        edges(&moved)
            .iter()
            .any(|(c, d)| effopt::geometry::polygon::segments_intersect(a, b, c, d))
    }) || moved.iter().any(|p| inside(object, p))
        || object.iter().any(|p| inside(&moved, p))
}

/// A random star-shaped polygon around `centre` (simple by construction).
fn star(rng: &mut ChaCha8Rng, centre: [f64; 2], n: usize) -> Vec<Point2<f64>> {
    (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * (i as f64 + rng.random_range(0.1..0.9)) / n as f64;
            let r = rng.random_range(0.3..1.0);
            Point2::new(centre[0] + r * a.cos(), centre[1] + r * a.sin())
        })
        .collect()
}

#[test]
fn the_first_touch_matches_a_brute_force_sweep() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut touched = 0;
    for case in 0..40 {
        let y = rng.random_range(-1.0..1.0);
        let object = star(&mut rng, [2.5, y], 5 + case % 7);
        let jaw = star(&mut rng, [0.0, 0.0], 4 + case % 9);
        match close_jaw(&object, &jaw, 1e-6, 1e-12) {
            Some(c) => {
                touched += 1;
                let tau = c.travel;
                // Sweeping the jaw in from far away in steps of 1e-3: no overlap until just
                // before the computed first touch, overlap just after it.
                let mut t = tau - 6.0;
                while t < tau - 1e-6 {
                    assert!(
                        !overlaps(&object, &jaw, t),
                        "case {case}: overlap at {t} < {tau}"
                    );
                    t += 1e-3;
                }
                assert!(!overlaps(&object, &jaw, tau - 1e-6), "case {case}");
                assert!(
                    overlaps(&object, &jaw, tau + 1e-6),
                    "case {case}: no overlap after"
                );
            }
            None => {
                for i in 0..2000 {
                    let t = -6.0 + 12.0 * f64::from(i) / 2000.0;
                    assert!(!overlaps(&object, &jaw, t), "case {case}: overlap at {t}");
                }
            }
        }
    }
    assert!(touched > 20, "{touched}");
}

#[test]
fn the_figure_renders_with_resvg() {
    let problem = square_problem(0.5, 0.5);
    let p = Perturbation {
        position: 0.1,
        ..Perturbation::default()
    };
    let r = run(&problem, &faces_design(), p, 200, 3, 2);
    let svg = effopt::render::robustness::robustness_svg(&problem, &r);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let dots = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("failing-touch"))
        .count();
    assert_eq!(dots, r.objects[0].failing_first_touches.len());
    assert!(dots > 0);
    let tree = resvg::usvg::Tree::from_str(&svg, &resvg::usvg::Options::default()).unwrap();
    let size = tree.size().to_int_size();
    let mut pixmap = resvg::tiny_skia::Pixmap::new(size.width(), size.height()).unwrap();
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::default(),
        &mut pixmap.as_mut(),
    );
    let inked = pixmap
        .pixels()
        .iter()
        .filter(|p| p.red() < 200 || p.green() < 200 || p.blue() < 200)
        .count();
    assert!(inked > 1000, "{inked} inked pixels");
}

#[test]
fn a_robustness_section_expands_the_objects_into_perturbed_copies() {
    let base = std::fs::read_to_string("problems/grasp-torque.toml").unwrap();
    let text = format!("{base}\n[robustness]\nvariations = 2\nshape = 0.01\nseed = 3\n");
    let path = Path::new("grasp-torque-robust.toml");
    let Problem::Grasp(expanded) = parse_str(&text, Format::Toml, path).unwrap() else {
        panic!("not a grasp problem");
    };
    let Problem::Grasp(original) = parse_str(&base, Format::Toml, path).unwrap() else {
        panic!("not a grasp problem");
    };
    let k = original.objects.len();
    assert_eq!(expanded.objects.len(), 3 * k);
    for (i, o) in expanded.objects.iter().enumerate() {
        let nominal = &original.objects[i % k];
        assert_eq!(o.object.contacts, nominal.object.contacts);
        let moved = o
            .object
            .vertices_as_written
            .iter()
            .zip(&nominal.object.vertices_as_written)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        if i < k {
            assert_eq!(moved, 0.0, "the originals come first, unchanged");
        } else {
            let (lo, hi) = nominal.object.polygon.bounds();
            assert!(
                moved > 0.0 && moved < 0.1 * (hi - lo).norm(),
                "copy {i}: {moved}"
            );
        }
    }
    // The nominal read keeps the originals only.
    let options = effopt::io::LoadOptions {
        nominal: true,
        ..effopt::io::LoadOptions::default()
    };
    let Problem::Grasp(nominal) =
        effopt::io::parse_str_with(&text, Format::Toml, path, &options).unwrap()
    else {
        panic!("not a grasp problem");
    };
    assert_eq!(nominal, original);
    // A section without copies is refused, naming the field.
    let bad = format!("{base}\n[robustness]\nvariations = 0\n");
    let err = parse_str(&bad, Format::Toml, path).unwrap_err().to_string();
    assert!(err.contains("robustness.variations"), "{err}");
}

#[test]
fn the_command_writes_the_report_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("square.toml");
    std::fs::write(
        &problem,
        r#"kind = "grasp"
restarts = 1
[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
contacts = [{ edge = 3, jaw = 0, t = 0.5 }, { edge = 1, jaw = 1, t = 0.5 }]
"#,
    )
    .unwrap();
    let solution = dir.path().join("solution.json");
    let file = serde_json::json!({
        "kind": "grasp", "runs": 1, "seconds": 0.0, "solutions": [faces_design()],
    });
    std::fs::write(&solution, file.to_string()).unwrap();
    let out = dir.path().join("out");
    let status = assert_cmd::Command::cargo_bin("effopt")
        .unwrap()
        .args(["robustness"])
        .arg(&problem)
        .arg(&solution)
        .args([
            "--samples",
            "300",
            "--seed",
            "4",
            "--position",
            "0.005",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    let report: RobustnessReport =
        serde_json::from_str(&std::fs::read_to_string(out.join("robustness.json")).unwrap())
            .unwrap();
    assert_eq!(report.samples, 300);
    assert_eq!(report.perturbation.position, 0.005);
    let svg = std::fs::read_to_string(out.join("robustness.svg")).unwrap();
    roxmltree::Document::parse(&svg).unwrap();
    // A rank the solution does not hold is invalid input.
    let status = assert_cmd::Command::cargo_bin("effopt")
        .unwrap()
        .args(["robustness"])
        .arg(&problem)
        .arg(&solution)
        .args(["--rank", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(status.status.code(), Some(2));
}

/// A design made for a `[robustness]` section's copies (shape noise only) is measured at the
/// default perturbation, which varies more than shape: the command says so, and says nothing
/// once only the shape is varied.
#[test]
fn a_design_for_robustness_copies_is_told_what_the_default_perturbs() {
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("square-robust.toml");
    std::fs::write(
        &problem,
        r#"kind = "grasp"
restarts = 1
[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
contacts = [{ edge = 3, jaw = 0, t = 0.5 }, { edge = 1, jaw = 1, t = 0.5 }]
[robustness]
variations = 1
shape = 0.01
"#,
    )
    .unwrap();
    // The faces design with a grasp of the copy too (the originals' grasps come first).
    let mut design = serde_json::to_value(faces_design()).unwrap();
    let grasp = design["grasps"][0].clone();
    design["grasps"] = serde_json::json!([grasp.clone(), grasp]);
    let solution = dir.path().join("solution.json");
    let file = serde_json::json!({
        "kind": "grasp", "runs": 1, "seconds": 0.0, "solutions": [design],
    });
    std::fs::write(&solution, file.to_string()).unwrap();
    let measure = |extra: &[&str], out: &str| {
        let o = assert_cmd::Command::cargo_bin("effopt")
            .unwrap()
            .args(["robustness"])
            .arg(&problem)
            .arg(&solution)
            .args(["--samples", "50", "--seed", "4"])
            .args(extra)
            .arg("--out")
            .arg(dir.path().join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{o:?}");
        String::from_utf8(o.stderr).unwrap()
    };
    let err = measure(&[], "default");
    assert!(err.contains("made for its `[robustness]` copies"), "{err}");
    let err = measure(
        &[
            "--position",
            "0",
            "--rotation",
            "0",
            "--opening",
            "0",
            "--jaw-shape",
            "0",
        ],
        "shape-only",
    );
    assert!(!err.contains("[robustness]"), "{err}");
}
