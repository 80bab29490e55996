//! Jaw shapes (thesis Sec. 3.1.2 steps 1-4) and grasp verification on hand-built grasps of a
//! square and a hexagon, a deliberately bad configuration, an object whose sweep cuts a jaw
//! through, and random rotations.

use effopt::geometry::{Polygon, Pose};
use effopt::grasp::config::{contact_in_jaw, ObjectGrasp};
use effopt::grasp::jaws::{build_jaws, JawError, JawSettings};
use effopt::grasp::problem::{
    DesignObject, EdgeContact, GraspObject, GraspProblem, GripperCost, Jaw,
};
use effopt::grasp::verify::{verify_grasp, verify_grasp_with, VerifySettings};
use nalgebra::Point2;
use proptest::prelude::*;

const TOL: f64 = 1e-6;

fn object(verts: &[[f64; 2]], contacts: &[(usize, f64, Jaw)], pose: Pose) -> DesignObject {
    let v: Vec<Point2<f64>> = verts.iter().map(|p| Point2::new(p[0], p[1])).collect();
    DesignObject {
        object: GraspObject {
            polygon: Polygon::new(v.clone()).unwrap(),
            vertices_as_written: v,
            contacts: contacts
                .iter()
                .map(|&(edge, t, jaw)| EdgeContact { edge, t, jaw })
                .collect(),
        },
        pose,
        t_given: vec![true; contacts.len()],
        auto: None,
    }
}

fn problem(objects: Vec<DesignObject>) -> GraspProblem {
    GraspProblem {
        name: None,
        friction: 0.3,
        preload: 1.0,
        torque_robust: false,
        wrench: [0.0; 3],
        cost: GripperCost::Compact,
        cost_weight: 1.0,
        restarts: 1,
        keep: 1,
        seed: 1,
        margin: 0.0,
        objects,
    }
}

const S3: f64 = 0.866_025_403_784_438_6; // sqrt(3) / 2

/// Square of side 2 (edge 1 right, edge 3 left), two contacts per jaw.
fn square(pose: Pose) -> DesignObject {
    object(
        &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
        &[
            (3, 0.3, Jaw::Zero),
            (3, 0.7, Jaw::Zero),
            (1, 0.3, Jaw::One),
            (1, 0.7, Jaw::One),
        ],
        pose,
    )
}

/// Regular hexagon of circumradius 1 with vertical left (edge 2) and right (edge 5) edges.
fn hexagon(pose: Pose) -> DesignObject {
    object(
        &[
            [S3, 0.5],
            [0.0, 1.0],
            [-S3, 0.5],
            [-S3, -0.5],
            [0.0, -1.0],
            [S3, -0.5],
        ],
        &[(2, 0.5, Jaw::Zero), (5, 0.5, Jaw::One)],
        pose,
    )
}

/// The intuitive grasp of an object at `pose` whose gripping width along the effector's x axis
/// is `width` centred on its origin: the effector at the object's origin turned by
/// `theta_rel`, shifted so the object sits `lift` above the jaw axis.
fn grasp(pose: Pose, theta_rel: f64, width: f64, lift: f64, n_contacts: usize) -> ObjectGrasp {
    let theta = pose.theta + theta_rel;
    // Move the effector by -lift along its own y axis: the object appears at +lift.
    let effector = Pose::new(
        pose.x + lift * theta.sin(),
        pose.y - lift * theta.cos(),
        theta,
    );
    let mut t = vec![0.5; n_contacts];
    if n_contacts == 4 {
        t = vec![0.3, 0.7, 0.3, 0.7];
    }
    ObjectGrasp {
        effector,
        opening: width,
        t,
    }
}

/// The square below, the hexagon `lift` above it in the jaw frames.
fn square_and_hexagon(lift: f64) -> (GraspProblem, Vec<ObjectGrasp>) {
    let ps = Pose::new(0.0, 0.0, 0.3);
    let ph = Pose::new(4.0, 1.0, -1.0);
    let p = problem(vec![square(ps), hexagon(ph)]);
    let g = vec![
        grasp(ps, 0.0, 2.0, 0.0, 4),
        grasp(ph, 0.0, 2.0 * S3, lift, 2),
    ];
    (p, g)
}

#[test]
fn intuitive_square_and_hexagon_jaws_touch_and_do_not_penetrate() {
    let (p, g) = square_and_hexagon(2.5);
    // The contacts sit on the jaw frames' y axes (x = 0).
    for (k, (o, gk)) in p.objects.iter().zip(&g).enumerate() {
        for i in 0..o.object.contacts.len() {
            let c = contact_in_jaw(o, gk, i);
            assert!(c.x.abs() < 1e-12, "object {k} contact {i}: {c}");
        }
    }
    let jaws = build_jaws(&p, &g, &JawSettings::default()).unwrap();
    for (j, shape) in jaws.iter().enumerate() {
        assert_eq!(shape.jaw.index(), j);
        assert!(shape.check.passed, "jaw {j}: {:?}", shape.check);
        assert_eq!(shape.check.contacts.len(), 3);
        assert_eq!(shape.touched_contacts().len(), 3);
        assert_eq!(shape.discarded_area, 0.0);
        // Material behind the contacts: jaw 0 on -x, jaw 1 on +x.
        let s = shape.jaw.closing_sign();
        assert!(shape.vertices.iter().all(|v| s * v[0] <= 1e-9));
        assert!(shape.vertices.iter().any(|v| s * v[0] < -0.5));
        assert!(shape.polygon.area() > 0.5);
    }
    let jaws_plain = [jaws[0].vertices.clone(), jaws[1].vertices.clone()];
    let v = verify_grasp(&p, &g, Some(&jaws_plain), TOL);
    assert!(v.passed, "{v:#?}");
    assert!(v.errors.is_empty());
    let q = &v.objects;
    // The contract's square: quality 2 with contacts at the edge middles; these are at 0.3/0.7.
    assert!(
        q.iter().all(|o| o.quality.is_some_and(|m| m > 0.0)),
        "{q:?}"
    );
    let clearance = v.contact_clearance.as_ref().unwrap();
    assert!(clearance.worst.abs() < 1e-9, "{clearance:?}");
    let inter = v.jaw_interpenetration.as_ref().unwrap();
    assert!(!inter.counted && inter.passed, "{inter:?}");
}

#[test]
fn a_contact_inside_another_objects_sweep_fails() {
    let (p, mut g) = square_and_hexagon(0.0);
    // Shift the hexagon's effector by +0.5 along its x axis: in jaw 0's frame the hexagon
    // moves to -0.5 and its sweep covers the square's jaw-0 contacts; in jaw 1's frame the
    // square's sweep covers the hexagon's jaw-1 contact (0.5 deep).
    let th = g[1].effector.theta;
    g[1].effector.x += 0.5 * th.cos();
    g[1].effector.y += 0.5 * th.sin();
    let v = verify_grasp(&p, &g, None, TOL);
    assert!(!v.passed);
    let c = v.contact_clearance.as_ref().unwrap();
    assert!(!c.passed && (c.violation - 0.5).abs() < 1e-9, "{c:?}");
    // The square's contacts (y = +-0.4) are nearer the sweep's slanted top/bottom than 0.5.
    assert!(v.objects[0].min_clearance < -0.3, "{:?}", v.objects);
    assert!(
        (v.objects[1].min_clearance + 0.5).abs() < 1e-9,
        "{:?}",
        v.objects
    );
    assert!(v.grasp_feasibility.as_ref().unwrap().passed);

    // The jaw built anyway cannot touch the covered contacts, and its check says so.
    let jaws = build_jaws(&p, &g, &JawSettings::default()).unwrap();
    assert!(!jaws[0].check.passed);
    let untouched: Vec<_> = jaws[0]
        .check
        .contacts
        .iter()
        .filter(|c| !c.touches)
        .map(|c| (c.object, c.contact))
        .collect();
    assert_eq!(untouched, vec![(0, 0), (0, 1)]);
    assert!(!jaws[1].check.passed);
    // It still penetrates nothing: the sweeps were subtracted.
    assert!(jaws[0].check.max_sweep_overlap <= jaws[0].check.area_tolerance);
}

#[test]
fn a_finite_sweep_length_checks_a_gripper_that_opens_less() {
    // The hexagon at the square's height but 5 behind it in both jaw frames: with the default
    // (conservative) sweep each object's sweep covers the other's contacts; a gripper opening
    // only 1 beyond each grasp never brings them together.
    let (p, mut g) = square_and_hexagon(0.0);
    let th = g[1].effector.theta;
    g[1].effector.x += 5.0 * th.cos();
    g[1].effector.y += 5.0 * th.sin();
    assert!(!verify_grasp(&p, &g, None, TOL).passed);
    let short = VerifySettings {
        sweep_length: Some(1.0),
        ..VerifySettings::default()
    };
    let v = verify_grasp_with(&p, &g, None, &short);
    assert!(v.passed, "{v:#?}");
    // Jaws cannot be built for it by steps 1-4, though: the short sweep of the hexagon lies
    // between the square's jaw-0 contacts and the jaw's back, and a front chain that is a
    // function of height cannot go around it; the check says so instead of hiding it.
    let jaws = build_jaws(
        &p,
        &g,
        &JawSettings {
            sweep_length: Some(1.0),
            ..JawSettings::default()
        },
    )
    .unwrap();
    assert!(!jaws[0].check.passed);
    assert!(jaws[0].check.max_sweep_overlap <= jaws[0].check.area_tolerance);
}

#[test]
fn bad_jaws_and_bad_t_fail_verification() {
    let (p, mut g) = square_and_hexagon(2.5);
    let jaws = build_jaws(&p, &g, &JawSettings::default()).unwrap();
    // Jaw 0 pushed 0.2 into the objects.
    let pushed: Vec<[f64; 2]> = jaws[0]
        .vertices
        .iter()
        .map(|v| [v[0] + 0.2, v[1]])
        .collect();
    let v = verify_grasp(&p, &g, Some(&[pushed, jaws[1].vertices.clone()]), TOL);
    assert!(!v.passed);
    assert!(!v.jaw_penetration.as_ref().unwrap().passed);
    assert!(!v.jaw_contacts.as_ref().unwrap().passed);
    assert!(v.jaw_penetration.as_ref().unwrap().violation >= 0.2 - 1e-9);
    // An invalid polygon is an error, not a panic.
    let v = verify_grasp(
        &p,
        &g,
        Some(&[vec![[0.0, 0.0]], jaws[1].vertices.clone()]),
        TOL,
    );
    assert!(!v.passed && v.errors.len() == 1, "{:?}", v.errors);
    // t outside [0, 1].
    g[1].t[0] = 1.25;
    let v = verify_grasp(&p, &g, None, TOL);
    let e = v.edge_positions.as_ref().unwrap();
    assert!(!v.passed && (e.violation - 0.25).abs() < 1e-12, "{e:?}");
    // Wrong counts are reported.
    let v = verify_grasp(&p, &g[..1], None, TOL);
    assert!(!v.passed && !v.errors.is_empty());
}

#[test]
fn an_infeasible_grasp_fails_feasibility() {
    // Both contacts on the square's left edge, one per jaw: jaw 1 would have to pull.
    let ps = Pose::identity();
    let sq = object(
        &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
        &[(3, 0.5, Jaw::Zero), (1, 0.5, Jaw::One)],
        ps,
    );
    let p = problem(vec![sq]);
    // Turned by 90 degrees the jaws push along the left/right edges' tangents.
    let g = vec![grasp(ps, std::f64::consts::FRAC_PI_2, 2.0, 0.0, 2)];
    let v = verify_grasp(&p, &g, None, TOL);
    let f = v.grasp_feasibility.as_ref().unwrap();
    assert!(!f.passed && f.violation == 1.0, "{f:?}");
    assert_eq!(v.objects[0].quality, None);
    assert!(!v.passed);
}

#[test]
fn a_contact_facing_away_from_its_jaw_is_inside_its_own_sweep() {
    // Jaw 0 on the square's right edge, jaw 1 on its left: each jaw would have to reach
    // through the square; each contact lies 1 inside its own object's sweep (the sweep's
    // top and bottom are 1 away).
    let ps = Pose::identity();
    let sq = object(
        &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
        &[(1, 0.5, Jaw::Zero), (3, 0.5, Jaw::One)],
        ps,
    );
    let p = problem(vec![sq]);
    let g = vec![grasp(ps, 0.0, 2.0, 0.0, 2)];
    let v = verify_grasp(&p, &g, None, TOL);
    let c = v.contact_clearance.as_ref().unwrap();
    assert!((c.worst + 1.0).abs() < 1e-9, "{c:?}");
    assert!(!v.passed);
}

#[test]
fn torque_robust_problems_check_problem_3_5() {
    let (mut p, g) = square_and_hexagon(2.5);
    p.torque_robust = true;
    let v = verify_grasp(&p, &g, None, TOL);
    let t = v.torque_robustness.as_ref().unwrap();
    assert!(t.counted);
    assert!(!v.grasp_feasibility.as_ref().unwrap().counted);
    for o in &v.objects {
        let [a, b] = o.torque_qualities.unwrap();
        if let (Some(a), Some(b)) = (a, b) {
            assert!((o.quality.unwrap() - (a + b)).abs() < 1e-12);
        } else {
            assert!(o.quality.is_none() && !t.passed);
        }
    }
}

#[test]
fn single_contact_jaws_are_blocks() {
    let ph = Pose::new(0.0, 0.0, 0.4);
    let p = problem(vec![hexagon(ph)]);
    let g = vec![grasp(ph, 0.0, 2.0 * S3, 0.0, 2)];
    let jaws = build_jaws(&p, &g, &JawSettings::default()).unwrap();
    for shape in &jaws {
        assert!(shape.check.passed, "{:?}", shape.check);
        assert_eq!(shape.touched_contacts(), vec![(0, shape.jaw.index())]);
        // size = bbox diagonal of the hexagon; block thickness 0.25 size, height 2 * 0.05 size.
        let size = (4.0 * S3 * S3 + 4.0_f64).sqrt();
        let expected = 0.25 * size * 0.1 * size;
        assert!(
            (shape.polygon.area() - expected).abs() < 1e-9,
            "{}",
            shape.polygon.area()
        );
    }
    assert!(
        verify_grasp(
            &p,
            &g,
            Some(&[jaws[0].vertices.clone(), jaws[1].vertices.clone()]),
            TOL
        )
        .passed
    );
}

#[test]
fn a_jaw_with_no_contacts_is_an_error() {
    let ps = Pose::identity();
    let sq = object(
        &[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]],
        &[(3, 0.5, Jaw::Zero)],
        ps,
    );
    let p = problem(vec![sq]);
    let g = vec![grasp(ps, 0.0, 2.0, 0.0, 1)];
    assert_eq!(
        build_jaws(&p, &g, &JawSettings::default()).unwrap_err(),
        JawError::NoContacts(1)
    );
}

#[test]
fn a_sweep_cutting_through_the_jaw_deepens_its_back() {
    // An L whose top bar overhangs its jaw-0 contact by 1.5, and a unit square above it: the
    // bar's sweep cuts jaw 0 in two unless its back moves behind the bar.
    let pl = Pose::identity();
    let l = object(
        &[
            [0.0, 0.0],
            [2.0, 0.0],
            [2.0, 2.0],
            [-1.5, 2.0],
            [-1.5, 1.5],
            [0.0, 1.5],
        ],
        &[(5, 0.5, Jaw::Zero), (1, 0.5, Jaw::One)],
        pl,
    );
    let pq = Pose::new(10.0, 0.0, 0.0);
    let sq = object(
        &[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
        &[(3, 0.5, Jaw::Zero), (1, 0.5, Jaw::One)],
        pq,
    );
    let p = problem(vec![l, sq]);
    let g = vec![
        ObjectGrasp {
            effector: Pose::new(1.0, 0.0, 0.0),
            opening: 2.0,
            t: vec![0.5, 0.5],
        },
        ObjectGrasp {
            effector: Pose::new(10.0, -3.0, 0.0),
            opening: 1.0,
            t: vec![0.5, 0.5],
        },
    ];
    let jaws = build_jaws(&p, &g, &JawSettings::default()).unwrap();
    let j0 = &jaws[0];
    assert!(j0.check.passed, "{:?}", j0.check);
    assert_eq!(j0.touched_contacts(), vec![(0, 0), (1, 0)]);
    assert!(j0.back_x < -1.5, "{}", j0.back_x);
    assert!(j0.discarded_area < 1e-9);
    assert!(jaws[1].check.passed, "{:?}", jaws[1].check);
    let v = verify_grasp(
        &p,
        &g,
        Some(&[j0.vertices.clone(), jaws[1].vertices.clone()]),
        TOL,
    );
    assert!(v.jaw_contacts.unwrap().passed && v.jaw_penetration.unwrap().passed);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Random world orientations, random small effector rotations relative to each object
    /// (corners then stick out behind the contacts and the jaws are carved around them), the
    /// hexagon above or below the square: the jaws pass their checks and verification.
    #[test]
    fn rotated_grasps_give_valid_jaws(
        th_s in -3.0..3.0f64,
        th_h in -3.0..3.0f64,
        rel_s in -0.25..0.25f64,
        rel_h in -0.25..0.25f64,
        lift in prop_oneof![-4.0..-2.6f64, 2.6..4.0f64],
    ) {
        let ps = Pose::new(0.0, 0.0, th_s);
        let ph = Pose::new(5.0, -2.0, th_h);
        let p = problem(vec![square(ps), hexagon(ph)]);
        // Gripping widths along the turned jaw axis: the contacts' separation along it.
        let g = vec![
            grasp(ps, rel_s, 2.0 / rel_s.cos(), 0.0, 4),
            grasp(ph, rel_h, 2.0 * S3 / rel_h.cos(), lift, 2),
        ];
        let jaws = build_jaws(&p, &g, &JawSettings::default()).unwrap();
        for shape in &jaws {
            prop_assert!(shape.check.passed, "{:?}", shape.check);
            prop_assert_eq!(shape.touched_contacts().len(), 3);
        }
        let plain = [jaws[0].vertices.clone(), jaws[1].vertices.clone()];
        let v = verify_grasp(&p, &g, Some(&plain), TOL);
        prop_assert!(v.passed, "{:#?}", v);
    }
}

/// The example problems' objects, each grasped at its file orientation across its bounding
/// box and stacked 3.5 apart along the jaws: every jaw passes its check and the whole
/// solution verifies (the T and M shapes of the non-convex set included).
#[test]
fn example_problems_stacked_grasps_give_valid_jaws() {
    for name in ["grasp-compact", "grasp-torque", "grasp-nonconvex"] {
        let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let effopt::io::Problem::Grasp(p) = effopt::io::load_problem(&path).unwrap() else {
            panic!("{name} is not a grasp problem");
        };
        let grasps: Vec<ObjectGrasp> = p
            .objects
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let (lo, hi) = o.object.polygon.bounds();
                let centre = o
                    .pose
                    .transform_point(&Point2::new(0.5 * (hi.x + lo.x), 0.0));
                let lift = 3.5 * k as f64;
                let th = o.pose.theta;
                ObjectGrasp {
                    effector: Pose::new(centre.x + lift * th.sin(), centre.y - lift * th.cos(), th),
                    opening: hi.x - lo.x,
                    t: o.object.contacts.iter().map(|c| c.t).collect(),
                }
            })
            .collect();
        let jaws = build_jaws(&p, &grasps, &JawSettings::default()).unwrap();
        for shape in &jaws {
            assert!(
                shape.check.passed,
                "{name} jaw {}: {:?}",
                shape.jaw.index(),
                shape.check
            );
        }
        let plain = [jaws[0].vertices.clone(), jaws[1].vertices.clone()];
        let v = verify_grasp(&p, &grasps, Some(&plain), TOL);
        assert!(v.passed, "{name}: {v:#?}");
    }
}
