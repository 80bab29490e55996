//! Grasp stability QP, Problems (3.1)/(3.5), and its metric (3.2): the contract's validation
//! cases, the Fig. 3-2 slice behaviour, the envelope-theorem gradient against finite
//! differences, and the scaling laws of Secs. 3.2.2 and 3.5.2.

use std::f64::consts::PI;

use effopt::geometry::Polygon;
use effopt::grasp::problem::{EdgeContact, GraspObject, GraspQualityProblem, Jaw, QualityObject};
use effopt::grasp::qp::{GraspQp, Preload, QpError, QpSettings};
use effopt::grasp::quality::evaluate;
use effopt::nlp::check::{check_gradient, CheckOptions};
use nalgebra::Point2;

fn object(vertices: &[[f64; 2]], contacts: &[(usize, f64, Jaw)]) -> GraspObject {
    let v: Vec<Point2<f64>> = vertices.iter().map(|p| Point2::new(p[0], p[1])).collect();
    GraspObject {
        polygon: Polygon::new(v.clone()).unwrap(),
        vertices_as_written: v,
        contacts: contacts
            .iter()
            .map(|&(edge, t, jaw)| EdgeContact { edge, t, jaw })
            .collect(),
    }
}

const SQUARE: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// The contract's square: side 2, centred; edge 3 is the left edge, edge 1 the right edge.
fn contract_square() -> GraspObject {
    object(&SQUARE, &[(3, 0.5, Jaw::Zero), (1, 0.5, Jaw::One)])
}

/// A regular hexagon with vertices at angles 0, 60, ..., 300 degrees (pointed left and right),
/// jaw 0 on the two left edges, jaw 1 on the two right edges: the intuitive grasp is theta = 0.
fn hexagon() -> GraspObject {
    let v: Vec<[f64; 2]> = (0..6)
        .map(|k| {
            let a = k as f64 * PI / 3.0;
            [a.cos(), a.sin()]
        })
        .collect();
    object(
        &v,
        &[
            (2, 0.5, Jaw::Zero),
            (3, 0.5, Jaw::Zero),
            (0, 0.5, Jaw::One),
            (5, 0.5, Jaw::One),
        ],
    )
}

/// A perturbed square (as in Fig. 3-2, no exact symmetry), written clockwise, two contacts per
/// jaw.
fn perturbed_square() -> GraspObject {
    let ccw = [[-1.05, -0.95], [0.97, -1.02], [1.03, 1.01], [-0.98, 0.96]];
    let cw: Vec<[f64; 2]> = ccw.iter().rev().copied().collect();
    // Written clockwise: edge 0 is v3 -> v2 (top), 1 is v2 -> v1 (right), 2 is v1 -> v0
    // (bottom), 3 is v0 -> v3 (left).
    object(
        &cw,
        &[
            (3, 0.3, Jaw::Zero),
            (3, 0.75, Jaw::Zero),
            (1, 0.35, Jaw::One),
            (1, 0.8, Jaw::One),
        ],
    )
}

fn qp(obj: &GraspObject, preload: Preload, wrench: [f64; 3]) -> GraspQp {
    GraspQp::new(obj, 0.3, preload, wrench, &QpSettings::default()).unwrap()
}

fn ts(obj: &GraspObject) -> Vec<f64> {
    obj.contacts.iter().map(|c| c.t).collect()
}

#[test]
fn contract_square_has_quality_exactly_two() {
    let problem = GraspQualityProblem {
        friction: 0.3,
        preload: 1.0,
        wrench: [0.0; 3],
        free_preload: false,
        objects: vec![QualityObject {
            object: contract_square(),
            theta: 0.0,
        }],
    };
    let report = evaluate(&problem, &QpSettings::default()).unwrap();
    let q = report.objects[0].quality.unwrap();
    assert!((q - 2.0).abs() < 1e-6, "quality {q}");
    assert!((report.objects[0].normal_forces[0] - 1.0).abs() < 1e-6);
    assert!((report.objects[0].normal_forces[1] - 1.0).abs() < 1e-6);

    let json: serde_json::Value = serde_json::to_value(&report).unwrap();
    let obj = json["objects"][0].as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort();
    assert_eq!(keys, ["normal_forces", "quality", "tangent_forces"]);
    assert_eq!(json.as_object().unwrap().len(), 1);
    assert_eq!(obj["normal_forces"].as_array().unwrap().len(), 2);
}

#[test]
fn infeasible_grasps_give_null() {
    // theta = pi: the jaws open instead of closing; and a grasp by jaw 0 alone cannot be
    // preloaded.
    let one_jaw = object(&SQUARE, &[(3, 0.5, Jaw::Zero), (1, 0.5, Jaw::Zero)]);
    let problem = GraspQualityProblem {
        friction: 0.3,
        preload: 1.0,
        wrench: [0.0; 3],
        free_preload: false,
        objects: vec![
            QualityObject {
                object: contract_square(),
                theta: PI,
            },
            QualityObject {
                object: one_jaw,
                theta: 0.0,
            },
            QualityObject {
                object: contract_square(),
                theta: 0.0,
            },
        ],
    };
    let report = evaluate(&problem, &QpSettings::default()).unwrap();
    assert_eq!(report.objects[0].quality, None);
    assert_eq!(report.objects[0].failure, Some(QpError::Infeasible));
    assert_eq!(report.objects[1].quality, None);
    assert!(report.objects[2].quality.is_some());
    let json = serde_json::to_string(&report).unwrap();
    assert!(
        json.starts_with(r#"{"objects":[{"quality":null,"normal_forces":[],"tangent_forces":[]}"#),
        "{json}"
    );

    // Beyond the friction cone: a vertical force on the two-contact square needs
    // mu c_n >= 1/2 per contact, but the preload gives c_n = 1 only for mu >= 1/2.
    let mut q = GraspQp::new(
        &contract_square(),
        0.3,
        Preload::Fixed(1.0),
        [0.0, 1.0, 0.0],
        &QpSettings::default(),
    )
    .unwrap();
    assert_eq!(q.solve(0.0, &[0.5, 0.5]).unwrap_err(), QpError::Infeasible);
    let mut q = GraspQp::new(
        &contract_square(),
        0.6,
        Preload::Fixed(1.0),
        [0.0, 1.0, 0.0],
        &QpSettings::default(),
    )
    .unwrap();
    assert!(q.solve(0.0, &[0.5, 0.5]).is_ok());
}

/// Samples `J_G*(theta)` on a grid over (-pi, pi]; `None` where infeasible.
fn slice(obj: &GraspObject, samples: usize) -> Vec<(f64, Option<f64>)> {
    let mut q = qp(obj, Preload::Fixed(1.0), [0.0; 3]);
    let t = ts(obj);
    (0..samples)
        .map(|k| {
            let theta = -PI + 2.0 * PI * (k as f64 + 0.5) / samples as f64;
            (theta, q.grasp_metric(theta, &t).ok())
        })
        .collect()
}

/// Fig. 3-2's qualities: one feasible interval of orientations around the intuitive grasp,
/// the metric smallest near it, rising monotonically away from it (until it is ten times its
/// minimum; further out Fig. 3-2 shows transitions) and steeply toward the infeasible
/// orientations (at both ends of the interval, over a thousand times its minimum).
fn assert_fig_3_2_slice(obj: &GraspObject, intuitive_theta: f64, name: &str) {
    let s = slice(obj, 720);
    assert!(s[0].1.is_none(), "{name}: feasible at -pi");
    let first = s
        .iter()
        .position(|p| p.1.is_some())
        .expect("nowhere feasible");
    let last = s.iter().rposition(|p| p.1.is_some()).unwrap();
    let feasible: Vec<(f64, f64)> = s[first..=last]
        .iter()
        .map(|&(th, m)| {
            (
                th,
                m.unwrap_or_else(|| panic!("{name}: infeasible at {th} inside")),
            )
        })
        .collect();
    let (k_min, &(theta_min, m_min)) = feasible
        .iter()
        .enumerate()
        .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .unwrap();
    assert!(
        (theta_min - intuitive_theta).abs() < 0.1,
        "{name}: minimum at {theta_min}, intuitive {intuitive_theta}"
    );
    let core = |m: f64| m <= 10.0 * m_min;
    let mut k = k_min;
    while k > 0 && core(feasible[k - 1].1) {
        assert!(
            feasible[k - 1].1 >= feasible[k].1,
            "{name}: dips at {}",
            feasible[k - 1].0
        );
        k -= 1;
    }
    let mut k = k_min;
    while k + 1 < feasible.len() && core(feasible[k + 1].1) {
        assert!(
            feasible[k + 1].1 >= feasible[k].1,
            "{name}: dips at {}",
            feasible[k + 1].0
        );
        k += 1;
    }
    for end in [feasible[0], feasible[feasible.len() - 1]] {
        assert!(end.1 > 1000.0 * m_min, "{name}: {end:?} vs minimum {m_min}");
    }
}

/// A perturbed hexagon (radii and angles off the regular ones), two contacts per jaw.
fn perturbed_hexagon() -> GraspObject {
    let r = [1.0, 1.06, 0.95, 1.03, 0.97, 1.04];
    let d = [0.0, 0.05, -0.04, 0.03, 0.02, -0.05];
    let v: Vec<[f64; 2]> = (0..6)
        .map(|k| {
            let a = k as f64 * PI / 3.0 + d[k];
            [r[k] * a.cos(), r[k] * a.sin()]
        })
        .collect();
    object(
        &v,
        &[
            (2, 0.45, Jaw::Zero),
            (3, 0.55, Jaw::Zero),
            (0, 0.5, Jaw::One),
            (5, 0.4, Jaw::One),
        ],
    )
}

#[test]
fn square_slice_behaves_as_fig_3_2() {
    assert_fig_3_2_slice(&contract_square(), 0.0, "square");
    assert_fig_3_2_slice(&perturbed_square(), 0.0, "perturbed square");
}

#[test]
fn hexagon_slice_behaves_as_fig_3_2() {
    assert_fig_3_2_slice(&perturbed_hexagon(), 0.0, "perturbed hexagon");
    // The regular hexagon's slice is symmetric and smallest at the intuitive grasp; its
    // boundary at +-60 degrees is degenerate (two contacts lose their load exactly where the
    // other two become an opposing pair), so the metric stays finite there.
    let s = slice(&hexagon(), 360);
    let m = |k: usize| s[k].1;
    for (low, high) in s[..180].iter().zip(s[180..].iter().rev()) {
        match (low.1, high.1) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-6 * a, "{a} vs {b}"),
            (None, None) => {}
            other => panic!("asymmetric feasibility at {}: {other:?}", low.0),
        }
    }
    let feasible: Vec<f64> = s.iter().filter_map(|p| p.1).collect();
    let min = feasible.iter().copied().fold(f64::INFINITY, f64::min);
    assert!((m(180).unwrap() - min).abs() < 1e-3 * min);
}

#[test]
fn preload_scaling_scales_metric_quadratically() {
    // Sec. 3.2.2: F -> alpha F gives J_G* -> alpha^2 J_G* (w = 0); with a wrench, scaling
    // both F and w does the same (the QP is homogeneous in (r, q, c, F, w)).
    for obj in [hexagon(), perturbed_square()] {
        let t = ts(&obj);
        for wrench in [[0.0; 3], [0.05, -0.1, 0.02]] {
            let base = qp(&obj, Preload::Fixed(1.0), wrench)
                .grasp_metric(0.1, &t)
                .unwrap();
            for alpha in [0.5, 3.0] {
                let w = wrench.map(|v| alpha * v);
                let scaled = qp(&obj, Preload::Fixed(alpha), w)
                    .grasp_metric(0.1, &t)
                    .unwrap();
                let expected = alpha * alpha * base;
                assert!(
                    (scaled - expected).abs() < 1e-6 * expected,
                    "{scaled} vs {expected}"
                );
            }
        }
    }
}

#[test]
fn free_preload_torque_metric_scales_with_wrench_and_matches_closed_form() {
    // Problem (3.5) on the two-contact square at theta = 0: a torque tau needs tangential
    // forces tau/2 at each contact, so c_n >= |tau| / (2 mu), q_j = c_n, and
    // J_G* = 2 c_n^2 / L^2 = tau^2 / (2 mu^2) with L = 1.
    let obj = contract_square();
    for tau in [1.0, -1.0, 2.5] {
        let mut q = qp(&obj, Preload::Free, [0.0, 0.0, tau]);
        let s = q.solve(0.0, &[0.5, 0.5]).unwrap();
        let expected = tau * tau / (2.0 * 0.3 * 0.3);
        assert!(
            (s.grasp_metric - expected).abs() < 1e-6 * expected,
            "{tau}: {s:?}"
        );
        assert!((s.preload - tau.abs() / 0.6).abs() < 1e-6);
    }
    // Sec. 3.5.2: w -> alpha w gives alpha^2 J_G*, for any object.
    let hex = hexagon();
    let t = ts(&hex);
    let mut q = qp(&hex, Preload::Free, [0.0, 0.0, 1.0]);
    let base = q.grasp_metric(0.2, &t).unwrap();
    q.set_wrench([0.0, 0.0, 3.0]).unwrap();
    let scaled = q.grasp_metric(0.2, &t).unwrap();
    assert!((scaled - 9.0 * base).abs() < 1e-6 * scaled);
    // With no wrench and a free preload nothing needs to be squeezed.
    q.set_wrench([0.0; 3]).unwrap();
    assert!(q.grasp_metric(0.2, &t).unwrap().abs() < 1e-8);
}

/// Checks the envelope gradient against central differences of the QP's optimal value at
/// `(theta, t)`; the parameter vector is `[theta, t_0, ...]`.
fn assert_gradient(obj: &GraspObject, preload: Preload, wrench: [f64; 3], theta: f64, t: &[f64]) {
    let mut value_qp = qp(obj, preload, wrench);
    let mut grad_qp = qp(obj, preload, wrench);
    let mut x = vec![theta];
    x.extend_from_slice(t);
    let opts = CheckOptions {
        step: 1e-5,
        rel_tol: 1e-4,
        abs_tol: 1e-5,
        ..CheckOptions::default()
    };
    let rep = check_gradient(
        &x,
        |x| value_qp.grasp_metric(x[0], &x[1..]).unwrap(),
        |x, g| {
            grad_qp.metric_and_gradient(x[0], &x[1..], g).unwrap();
        },
        &opts,
    );
    assert!(
        rep.passed(),
        "{preload:?} {wrench:?} theta {theta} t {t:?}: {rep}"
    );
}

#[test]
fn envelope_gradient_matches_finite_differences() {
    let hex = hexagon();
    let sq = perturbed_square();
    for &(theta, ref t) in &[
        (0.0, vec![0.5, 0.5, 0.5, 0.5]),
        (0.25, vec![0.3, 0.6, 0.45, 0.7]),
    ] {
        assert_gradient(&hex, Preload::Fixed(1.0), [0.0; 3], theta, t);
        assert_gradient(&hex, Preload::Fixed(1.0), [0.05, -0.08, 0.03], theta, t);
        assert_gradient(&hex, Preload::Free, [0.0, 0.0, 1.0], theta, t);
        assert_gradient(&hex, Preload::Free, [0.0, 0.0, -1.0], theta, t);
    }
    for theta in [-0.4, 0.05, 0.5] {
        let t = [0.3, 0.75, 0.35, 0.8];
        assert_gradient(&sq, Preload::Fixed(1.0), [0.0; 3], theta, &t);
        assert_gradient(&sq, Preload::Free, [0.0, 0.0, 1.0], theta, &t);
    }
    // The two-contact square: c_t is determined, the closed form 2 / cos^4 has
    // d/dtheta = 8 sin / cos^5.
    let c = contract_square();
    assert_gradient(&c, Preload::Fixed(1.0), [0.0; 3], 0.6, &[0.4, 0.7]);
    let mut q = qp(&c, Preload::Fixed(1.0), [0.0; 3]);
    let mut g = [0.0; 3];
    q.metric_and_gradient(0.6, &[0.5, 0.5], &mut g).unwrap();
    let expected = 8.0 * 0.6f64.sin() / 0.6f64.cos().powi(5);
    assert!(
        (g[0] - expected).abs() < 1e-5 * expected,
        "{g:?} vs {expected}"
    );
}
