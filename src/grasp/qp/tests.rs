//! Unit tests of the grasp QP workspace on the contract's square.
use super::*;
use crate::geometry::Polygon;
use crate::grasp::problem::{EdgeContact, Jaw};
use nalgebra::Point2;

fn square(contacts: Vec<EdgeContact>) -> GraspObject {
    let v: Vec<Point2<f64>> = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
        .iter()
        .map(|p| Point2::new(p[0], p[1]))
        .collect();
    GraspObject {
        polygon: Polygon::new(v.clone()).unwrap(),
        vertices_as_written: v,
        contacts,
    }
}

fn opposing() -> GraspObject {
    // Edge 3 is the left edge (x = -1), edge 1 the right edge (x = +1).
    square(vec![
        EdgeContact {
            edge: 3,
            t: 0.5,
            jaw: Jaw::Zero,
        },
        EdgeContact {
            edge: 1,
            t: 0.5,
            jaw: Jaw::One,
        },
    ])
}

#[test]
fn intuitive_square_grasp_has_metric_two() {
    let mut qp = GraspQp::new(
        &opposing(),
        0.3,
        Preload::Fixed(1.0),
        [0.0; 3],
        &QpSettings::default(),
    )
    .unwrap();
    let s = qp.solve(0.0, &[0.5, 0.5]).unwrap().clone();
    assert!((s.grasp_metric - 2.0).abs() < 1e-7, "{s:?}");
    assert!((s.q[0] - 1.0).abs() < 1e-6 && (s.q[1] - 1.0).abs() < 1e-6);
    assert!((s.normal_forces[0] - 1.0).abs() < 1e-7);
    assert!((s.normal_forces[1] - 1.0).abs() < 1e-7);
    assert!(s.tangent_forces.iter().all(|f| f.abs() < 1e-7));
    assert!((s.preload - 1.0).abs() < 1e-9);
}

#[test]
fn opposing_square_matches_closed_form() {
    // Two opposing contacts make the object a two-force body: c = F / cos(theta) along the
    // contact normals, q_j = F / cos^2(theta), r = 0, so J_G* = 2 F^2 / cos^4(theta) / L^2.
    let mut qp = GraspQp::new(
        &opposing(),
        0.3,
        Preload::Fixed(1.0),
        [0.0; 3],
        &QpSettings::default(),
    )
    .unwrap();
    for theta in [-1.2, -0.7, -0.2, 0.3, 0.9, 1.3] {
        let m = qp.grasp_metric(theta, &[0.5, 0.5]).unwrap();
        let expected = 2.0 / theta.cos().powi(4);
        assert!(
            (m - expected).abs() < 1e-6 * expected,
            "{theta}: {m} vs {expected}"
        );
    }
}

#[test]
fn jaws_pulling_is_infeasible() {
    let mut qp = GraspQp::new(
        &opposing(),
        0.3,
        Preload::Fixed(1.0),
        [0.0; 3],
        &QpSettings::default(),
    )
    .unwrap();
    assert_eq!(qp.solve(3.0, &[0.5, 0.5]).unwrap_err(), QpError::Infeasible);
    let mut g = [0.0; 3];
    assert_eq!(qp.gradient(&mut g).unwrap_err(), QpError::NotSolved);
    // The workspace recovers after an infeasible solve.
    assert!((qp.grasp_metric(0.0, &[0.5, 0.5]).unwrap() - 2.0).abs() < 1e-7);
}

#[test]
fn rejects_bad_input() {
    let s = QpSettings::default();
    let empty = square(vec![]);
    assert_eq!(
        GraspQp::new(&empty, 0.3, Preload::Fixed(1.0), [0.0; 3], &s).unwrap_err(),
        QpError::NoContacts
    );
    assert!(matches!(
        GraspQp::new(&opposing(), -0.1, Preload::Fixed(1.0), [0.0; 3], &s),
        Err(QpError::BadFriction(_))
    ));
    assert!(matches!(
        GraspQp::new(&opposing(), 0.3, Preload::Fixed(0.0), [0.0; 3], &s),
        Err(QpError::BadPreload(_))
    ));
    let mut qp = GraspQp::new(&opposing(), 0.3, Preload::Fixed(1.0), [0.0; 3], &s).unwrap();
    assert!(matches!(
        qp.solve(0.0, &[0.5]),
        Err(QpError::WrongContactCount {
            expected: 2,
            got: 1
        })
    ));
    assert_eq!(
        qp.solve(f64::NAN, &[0.5, 0.5]).unwrap_err(),
        QpError::NonFiniteParameter
    );
}

#[test]
fn zero_friction_square_is_solved() {
    let mut qp = GraspQp::new(
        &opposing(),
        0.0,
        Preload::Fixed(1.0),
        [0.0; 3],
        &QpSettings::default(),
    )
    .unwrap();
    assert!((qp.grasp_metric(0.0, &[0.5, 0.5]).unwrap() - 2.0).abs() < 1e-7);
}

/// Two contacts on the left edge (jaw 0) and two on the right edge (jaw 1).
fn four_contacts(t: [f64; 4]) -> GraspObject {
    let c = |edge, t, jaw| EdgeContact { edge, t, jaw };
    square(vec![
        c(3, t[0], Jaw::Zero),
        c(3, t[1], Jaw::Zero),
        c(1, t[2], Jaw::One),
        c(1, t[3], Jaw::One),
    ])
}

#[test]
fn held_active_set_reproduces_the_qp_and_its_gradient() {
    // Problem (3.5) at a unit torque: the friction cones of some contacts become active.
    let mut with_active_rows = 0;
    let mut solved = 0;
    for (k, theta) in [-0.5, -0.25, 0.0, 0.15, 0.3].into_iter().enumerate() {
        for t in [
            [0.2, 0.8, 0.3, 0.7],
            [0.1, 0.4, 0.6, 0.9],
            [0.45, 0.55, 0.2, 0.5],
        ] {
            let object = four_contacts(t);
            let wrench = [0.0, 0.0, if k % 2 == 0 { 1.0 } else { -1.0 }];
            let s = QpSettings::default();
            let mut qp = GraspQp::new(&object, 0.3, Preload::Free, wrench, &s).unwrap();
            let Ok(sol) = qp.solve(theta, &t) else {
                continue;
            };
            solved += 1;
            let metric = sol.grasp_metric;
            let mut g = [0.0; 5];
            qp.gradient(&mut g).unwrap();
            let active = qp.active_set().unwrap().to_vec();
            with_active_rows += usize::from(active.iter().any(|&a| a));
            let held = qp.solve_fixed(theta, &t, &active).unwrap();
            assert!(qp.active_set().is_none());
            assert!(
                (held.metric - metric).abs() <= 1e-6 * metric,
                "{theta} {t:?}: {} vs {metric}",
                held.metric
            );
            assert!(
                held.margin >= -1e-7,
                "{theta} {t:?}: margin {}",
                held.margin
            );
            let mut gh = [0.0; 5];
            qp.gradient(&mut gh).unwrap();
            for (a, b) in g.iter().zip(&gh) {
                assert!((a - b).abs() <= 1e-5 * (1.0 + a.abs()), "{g:?} vs {gh:?}");
            }
            // The held system's gradient against central differences of its own metric.
            let h = 1e-6;
            let mut p = [theta, t[0], t[1], t[2], t[3]];
            for v in 0..5 {
                let base = p[v];
                p[v] = base + h;
                let up = qp.solve_fixed(p[0], &p[1..], &active).unwrap().metric;
                p[v] = base - h;
                let down = qp.solve_fixed(p[0], &p[1..], &active).unwrap().metric;
                p[v] = base;
                let fd = (up - down) / (2.0 * h);
                assert!(
                    (fd - gh[v]).abs() <= 1e-4 * (1.0 + fd.abs()),
                    "{theta} {t:?} variable {v}: {fd} vs {}",
                    gh[v]
                );
            }
            // Holding every cone row instead is not the QP's solution where some were free.
            if active.iter().any(|&a| !a) {
                let all = vec![true; active.len()];
                let wrong = qp.solve_fixed(theta, &t, &all).unwrap();
                assert!(
                    wrong.margin < 0.0 || (wrong.metric - metric).abs() <= 1e-6 * metric,
                    "{wrong:?}"
                );
            }
        }
    }
    assert!(solved >= 10, "{solved} solves");
    assert!(
        with_active_rows > 0,
        "no sample with an active friction cone"
    );
}
