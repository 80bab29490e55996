use super::*;
use crate::contact::exact::exact_check;
use crate::contact::samples;
use crate::io::{parse_str, Format, Problem};

fn contact(text: &str) -> ContactProblem {
    match parse_str(text, Format::Toml, std::path::Path::new("test.toml")) {
        Ok(Problem::Contact(p)) => p,
        other => panic!("not a contact problem: {other:?}"),
    }
}

/// A hexagon spun about its centre, a theta-only effector at the origin touching one edge's
/// middle, with a turn-rate limit: only `theta = 0` meets continuity within the limit (the edge
/// midpoint's chord is along its mean tangent), and the contact path, the hexagon's inscribed
/// circle, lies inside the other snapshots.
fn hex_spin(steps: usize, turn: f64) -> ContactProblem {
    contact(&format!(
        r#"
kind = "contact"
[effector]
dofs = ["theta"]
max_turn_rate = {turn}
[object]
polygon = {{ regular = 6, radius = 1.0, center = [1.5, 0.0] }}
[motion]
steps = {steps}
rotate = {{ pivot = [1.5, 0.0], angle = 6.283185307179586 }}
[[contacts]]
edge = 3
t = 0.5
"#
    ))
}

#[test]
fn a_spinning_hexagon_with_a_turn_limit_is_determined_and_penetrates() {
    let p = hex_spin(24, 0.25);
    let kin = Kinematics::new(&p);
    let Determination::Determined(state) = determine(&p, &kin) else {
        panic!("not determined: {:?}", determine(&p, &kin));
    };
    for e in &state.poses {
        assert!(e.theta.abs() < 1e-9, "theta {}", e.theta);
    }
    let check = exact_check(&p, &kin, &state);
    assert!(check.violations.continuity < 1e-9);
    assert!(check.violations.rates <= 0.0);
    assert!(
        check.violations.non_penetration > 0.01,
        "{:?}",
        check.violations
    );
}

#[test]
fn without_a_turn_limit_the_spinning_hexagon_is_still_determined() {
    // Over the whole turn `g` also vanishes where the two tangents are opposite; `f` rules
    // that false root out, so theta = 0 is the one root at every step.
    let p = hex_spin(24, 1e6);
    let kin = Kinematics::new(&p);
    let Determination::Determined(state) = determine(&p, &kin) else {
        panic!("not determined: {:?}", determine(&p, &kin));
    };
    assert!(state.poses.iter().all(|e| e.theta.abs() < 1e-9));
}

#[test]
fn the_square_slide_leaves_free_dofs() {
    let p = samples::square_slide(10);
    let kin = Kinematics::new(&p);
    let Determination::Underdetermined(why) = determine(&p, &kin) else {
        panic!("determined");
    };
    assert!(why.contains("free DOFs"), "{why}");
}

#[test]
fn a_free_start_is_not_determined() {
    let mut p = hex_spin(6, 0.25);
    p.effector.fix_start = false;
    let kin = Kinematics::new(&p);
    assert!(matches!(
        determine(&p, &kin),
        Determination::Underdetermined(_)
    ));
}

/// A triangle carried along a bent path with three contacts on its edges; the effector
/// translates (`dofs x, y`, N_c = 3 > N_d = 2) or also turns (`x, y, theta`, rate limits):
/// following the object rigidly is the only motion.
fn following(rotating: bool) -> ContactProblem {
    let (dofs, limits, second) = if rotating {
        (
            r#"["x", "y", "theta"]"#,
            "max_speed = 0.5\nmax_turn_rate = 0.3",
            "[1.0, 0.6, 0.8]",
        )
    } else {
        (r#"["x", "y"]"#, "", "[1.0, 0.6, 0.0]")
    };
    contact(&format!(
        r#"
kind = "contact"
[effector]
dofs = {dofs}
start = [0.2, -0.3, 0.0]
{limits}
[object]
polygon = [[0.0, 0.0], [1.0, 0.0], [0.3, 0.8]]
[motion]
steps = 8
keyframes = [ {{ step = 0, pose = [0.0, 0.0, 0.0] }},
              {{ step = 4, pose = [1.0, 0.0, 0.0] }},
              {{ step = 8, pose = {second} }} ]
interpolation = "linear"
[[contacts]]
edge = 0
t = 0.3
[[contacts]]
edge = 1
t = 0.6
[[contacts]]
edge = 2
t = 0.5
"#
    ))
}

#[test]
fn an_over_determined_consistent_follower_is_determined_and_feasible() {
    for rotating in [false, true] {
        let p = following(rotating);
        let kin = Kinematics::new(&p);
        let Determination::Determined(state) = determine(&p, &kin) else {
            panic!("rotating {rotating}: {:?}", determine(&p, &kin));
        };
        // The effector follows the object: E[k] = O[k] O[0]^-1 E[0].
        let o0 = p.steps[0].pose;
        for (k, e) in state.poses.iter().enumerate() {
            let expected = p.steps[k]
                .pose
                .compose(&o0.inverse())
                .compose(&p.effector.start);
            assert!(
                (e.x - expected.x).abs() < 1e-9
                    && (e.y - expected.y).abs() < 1e-9
                    && (e.theta - expected.theta).abs() < 1e-9,
                "rotating {rotating}, step {k}: {e:?} vs {expected:?}"
            );
        }
        let check = exact_check(&p, &kin, &state);
        assert!(
            check.max_violation() <= p.solver.tolerance,
            "rotating {rotating}: {:?}",
            check.violations
        );
    }
}

#[test]
fn an_over_determined_inconsistent_problem_names_its_step() {
    // The same triangle turned about a point off its edges from step 2 on, the contacts off
    // their edges' middles: a translation cannot keep three contacts on their tangents.
    let p = contact(
        r#"
kind = "contact"
[effector]
dofs = ["x", "y"]
[object]
polygon = [[0.0, 0.0], [1.0, 0.0], [0.3, 0.8]]
[motion]
steps = 6
keyframes = [ { step = 0, pose = [0.0, 0.0, 0.0] },
              { step = 2, pose = [0.5, 0.0, 0.0] },
              { step = 6, pose = [0.5, 0.0, 0.6] } ]
interpolation = "linear"
[[contacts]]
edge = 0
t = 0.2
[[contacts]]
edge = 1
t = 0.3
[[contacts]]
edge = 2
t = 0.7
"#,
    );
    let kin = Kinematics::new(&p);
    let Determination::Inconsistent { step, residual } = determine(&p, &kin) else {
        panic!("{:?}", determine(&p, &kin));
    };
    assert_eq!(step, 3);
    assert!(residual > 1e-3, "{residual}");
}

#[test]
fn a_turning_effector_that_cannot_keep_up_is_inconsistent() {
    // The hexagon spun about a point away from its centre, the edge midpoint no longer moves
    // along its tangent; with a tiny turn-rate limit no theta within it meets continuity.
    let p = contact(
        r#"
kind = "contact"
[effector]
dofs = ["theta"]
max_turn_rate = 0.001
[object]
polygon = { regular = 6, radius = 1.0, center = [1.5, 0.0] }
[motion]
steps = 12
rotate = { pivot = [2.0, 0.5], angle = 1.0 }
[[contacts]]
edge = 3
t = 0.5
"#,
    );
    let kin = Kinematics::new(&p);
    let Determination::Inconsistent { step, residual } = determine(&p, &kin) else {
        panic!("{:?}", determine(&p, &kin));
    };
    assert_eq!(step, 1);
    assert!(residual > p.solver.tolerance);
}

#[test]
fn a_problem_whose_every_chain_of_roots_penetrates_has_no_motion() {
    // tests/data/no-motion-square.toml: a theta-only effector touching a square that moves off
    // while turning; from every continuity root of step 1 the step-0 contact point lies inside
    // the square of step 1.
    let file = contact(include_str!("../../tests/data/no-motion-square.toml"));
    assert!(matches!(
        continuity_determination(&file),
        Ok(Determination::NoMotion { step: 1, .. })
    ));
    // The test runs in internal units (`crate::contact::scale`), as `solve` and `check` do.
    let p = crate::contact::scale::ContactScale::of(&file)
        .to_internal(&file)
        .unwrap();
    let kin = Kinematics::new(&p);
    // Along the chain of unique roots some later step has several: the search over every
    // chain runs (`search.rs`), and it cuts each chain at step 1.
    let mut prev = p.effector.start;
    let several = (1..=p.num_intervals()).find(|&k| {
        let r = step_roots(&p, &kin, &[2], prev, k).expect("every step has roots");
        prev = r[0];
        r.len() >= 2
    });
    assert!(several.is_some_and(|k| k > 1), "{several:?}");
    let roots = step_roots(&p, &kin, &[2], p.effector.start, 1).expect("step 1 has roots");
    let Determination::NoMotion { step, chains, why } = determine(&p, &kin) else {
        panic!("{:?}", determine(&p, &kin));
    };
    assert_eq!(step, 1);
    assert!(chains >= 1);
    assert!(
        why.contains("inside the object of step 1 (Eq. 2.2)"),
        "{why}"
    );
    // The verdict is a fact about every motion: the roots, taken one by one, each penetrate.
    for e in roots {
        let mut poses = vec![p.effector.start; p.steps.len()];
        poses[1] = e;
        let state = state_of(&p, &kin, &[2], poses);
        let check = exact_check(&p, &kin, &state);
        assert!(check.violations.non_penetration > 1e-2, "{e:?}: {check:?}");
    }
}
