//! The pair formulation's properties: more contacts than DOFs, the best feasible point, the
//! exact Hessian against differences of the Lagrangian's gradient.

use std::sync::Arc;

use effopt::contact::costs::CostFunction;
use effopt::contact::nlp::{ContactNlp, NlpSettings};
use effopt::contact::{
    self, samples, Contact, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, SolveOptions,
    SolverSpec, Step,
};
use effopt::geometry::{Polygon, Pose};
use effopt::nlp::{NlpProblem, Status, StopRule};
use nalgebra::{Point2, Vector2};

/// A unit square moved by `motion(t)`; three contacts fixed on it; the effector may only
/// translate. The effector following the square rigidly satisfies continuity when the square
/// only translates (2 N_c = 6 equations, N_d + N_c = 5 unknowns per step).
fn three_contacts(motion: impl Fn(f64) -> Pose) -> ContactProblem {
    let square = Arc::new(
        Polygon::new(vec![
            Point2::new(-0.5, -0.5),
            Point2::new(0.5, -0.5),
            Point2::new(0.5, 0.5),
            Point2::new(-0.5, 0.5),
        ])
        .unwrap(),
    );
    let contacts = vec![
        Contact {
            point_o: Point2::new(0.5, -0.2),
            tangent_o: Vector2::new(0.0, 1.0),
        },
        Contact {
            point_o: Point2::new(-0.5, 0.1),
            tangent_o: Vector2::new(0.0, 1.0),
        },
        Contact {
            point_o: Point2::new(0.2, -0.5),
            tangent_o: Vector2::new(1.0, 0.0),
        },
    ];
    let n_t = 10;
    ContactProblem {
        name: Some("three contacts".into()),
        effector: EffectorSpec {
            dofs: DofSet {
                x: true,
                y: true,
                theta: false,
            },
            start: Pose::identity(),
            fix_start: true,
            max_speed: None,
            max_turn_rate: None,
        },
        steps: (0..=n_t)
            .map(|k| Step {
                object: square.clone(),
                pose: motion(k as f64 / n_t as f64),
                h: 1.0,
                contacts: contacts.clone(),
            })
            .collect(),
        obstacles: vec![],
        cost: vec![CostTerm {
            weight: 1.0,
            kind: CostKind::Motion {
                direction: Vector2::new(0.0, 1.0),
            },
        }],
        solver: SolverSpec::default(),
    }
}

#[test]
fn consistent_over_determined_continuity_solves() {
    let p = three_contacts(|t| Pose::new(0.3 * t, 0.2 * t, 0.0));
    let nlp = ContactNlp::new(&p, &NlpSettings::default(), vec![]).unwrap();
    // One of the six rows per step is redundant.
    assert_eq!(nlp.dropped_continuity_rows(), 10);
    assert!(nlp.num_constraints() >= 50);
    let out = contact::solve_with_costs(&p, &SolveOptions::default(), vec![], None).unwrap();
    // Three contacts on a translating effector: continuity alone determines the motion
    // (`contact::determined`), and that motion passes the exact check, so no solve runs.
    assert_eq!(out.solution.status, Status::Solved);
    assert_eq!(out.solution.termination.rule, StopRule::Determined);
    assert_eq!(out.solution.iterations, 0);
    // Every continuity row, kept or not, holds on the result.
    assert!(
        out.violations.continuity <= p.solver.tolerance,
        "{:?}",
        out.violations
    );
    // The effector follows the square: J_y = sum (0.02)^2.
    assert!((out.solution.objective - 10.0 * 0.02f64.powi(2)).abs() < 1e-7);
}

#[test]
fn inconsistent_over_determined_continuity_is_not_usable_with_a_reason() {
    // A rotating square cannot be followed by a translating effector at three contacts: no
    // pose of step 1 meets continuity (`contact::determined`), so the problem is `infeasible`
    // before any solve, with the step in the reason.
    let p = three_contacts(|t| Pose::new(0.0, 0.0, 0.5 * t));
    let out = contact::solve_with_costs(&p, &SolveOptions::default(), vec![], None).unwrap();
    let s = &out.solution;
    assert_eq!(s.status, Status::Infeasible);
    assert_eq!(s.termination.rule, StopRule::Determined);
    assert!(!s.status.is_usable());
    let reason = s.reason.clone().expect("a reason");
    assert!(
        reason.contains("no motion meets continuity") && reason.contains("step 1"),
        "{reason}"
    );
    assert!(out.violations.continuity > 1e-6);
}

#[test]
fn a_feasible_start_is_never_reported_worse() {
    // Jar opener 2 with one iteration: Ipopt's iterate is not feasible, the start is.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/problems/jar-2.toml");
    let effopt::io::Problem::Contact(mut p) = effopt::io::load_problem(path).unwrap() else {
        panic!("a contact problem")
    };
    p.solver.max_iterations = 1;
    let out = contact::solve_with_costs(&p, &SolveOptions::default(), vec![], None).unwrap();
    assert_ne!(out.solution.status, Status::Solved);
    assert!(out.best_feasible);
    assert!(out.solution.max_violation <= p.solver.tolerance);
    let check = contact::verify::verify(&p, &out.solution).unwrap();
    assert!(check.passed_for(&p), "{check:?}");
}

/// `grad f + J^T lambda` at `x`.
fn lagrangian_gradient(nlp: &mut ContactNlp<'_>, x: &[f64], lambda: &[f64]) -> Vec<f64> {
    let n = nlp.num_variables();
    let mut g = vec![0.0; n];
    nlp.gradient(x, &mut g).unwrap();
    let s = nlp.jacobian_structure();
    let mut v = vec![0.0; s.len()];
    nlp.jacobian_values(x, &mut v).unwrap();
    for (&(r, c), &j) in s.iter().zip(&v) {
        g[c] += lambda[r] * j;
    }
    g
}

fn check_hessian(p: &ContactProblem, seed: u64) {
    let mut nlp = ContactNlp::new(p, &NlpSettings::default(), vec![]).unwrap();
    assert!(nlp.has_exact_hessian());
    let n = nlp.num_variables();
    let m = nlp.num_constraints();
    let mut s = seed;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let x: Vec<f64> = nlp
        .initial_x()
        .to_vec()
        .iter()
        .map(|v| v + 0.03 * rnd())
        .collect();
    let lambda: Vec<f64> = (0..m).map(|_| rnd()).collect();
    let sigma = 0.7;
    let structure = nlp.hessian_structure().unwrap();
    let mut h = vec![0.0; structure.len()];
    nlp.hessian_values(&x, sigma, &lambda, &mut h).unwrap();
    let mut dense = vec![0.0; n * n];
    for (&(r, c), &v) in structure.iter().zip(&h) {
        dense[r * n + c] += v;
        if r != c {
            dense[c * n + r] += v;
        }
    }
    let step = 1e-6;
    let scaled: Vec<f64> = lambda.iter().map(|l| l / sigma).collect();
    let mut worst = 0.0f64;
    for j in 0..n {
        let mut xp = x.clone();
        let mut xm = x.clone();
        xp[j] += step;
        xm[j] -= step;
        let gp = lagrangian_gradient(&mut nlp, &xp, &scaled);
        let gm = lagrangian_gradient(&mut nlp, &xm, &scaled);
        for i in 0..n {
            let fd = sigma * (gp[i] - gm[i]) / (2.0 * step);
            let err = (fd - dense[i * n + j]).abs() / (1.0 + fd.abs());
            worst = worst.max(err);
        }
    }
    assert!(
        worst < 1e-4,
        "{:?}: worst relative Hessian error {worst}",
        p.name
    );
}

#[test]
fn exact_hessian_matches_differences() {
    let mut p = samples::square_slide(6);
    p.cost = vec![
        CostTerm {
            weight: 0.5,
            kind: CostKind::Proximity,
        },
        CostTerm {
            weight: 2.0,
            kind: CostKind::Motion {
                direction: Vector2::new(0.6, 0.8),
            },
        },
        CostTerm {
            weight: 1.5,
            kind: CostKind::PathLength { contacts: None },
        },
    ];
    check_hessian(&p, 3);
    check_hessian(&samples::pickup(6), 5);
}

#[test]
fn a_user_cost_falls_back_to_limited_memory() {
    struct Upright;
    impl CostFunction for Upright {
        fn value(&self, ctx: &effopt::contact::costs::CostContext<'_>) -> f64 {
            ctx.poses().iter().map(|p| p.theta * p.theta).sum()
        }
        fn gradient(
            &self,
            ctx: &effopt::contact::costs::CostContext<'_>,
            grad: &mut effopt::contact::costs::StateGradient<'_>,
        ) {
            for (k, p) in ctx.poses().iter().enumerate() {
                grad.add_pose(k, [0.0, 0.0, 2.0 * p.theta]);
            }
        }
    }
    let p = samples::square_slide(6);
    let user = Upright;
    let nlp = ContactNlp::new(
        &p,
        &NlpSettings::default(),
        vec![(1.0, &user as &dyn CostFunction)],
    )
    .unwrap();
    assert!(!nlp.has_exact_hessian());
    assert!(nlp.hessian_structure().is_none());
}
