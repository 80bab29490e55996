//! Units are arbitrary (`contact::scale`): a contact problem with every length multiplied by
//! `a` solves to the same status, the same iterations and the same design times `a`, with the
//! objective times `a^p` (`p` the cost term's power of length), and its solution verifies
//! against the scaled problem at the scaled tolerance. The scaled copies are made here, field
//! by field, not with the code under test.

mod contact_gen;

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use contact_gen::{generate, Family};
use effopt::contact::scale::ContactScale;
use effopt::contact::solution::ContactSolution;
use effopt::contact::{self, verify, ContactProblem, CostKind, SolveOptions};
use effopt::geometry::{Polygon, Pose};
use effopt::io::{load_problem, parse_str, Format, Problem};
use effopt::nlp::{Status, StopRule};
use nalgebra::Point2;

/// The factors every problem is solved at (besides 1).
const FACTORS: [f64; 3] = [1e-3, 1e3, 25.4];

fn polygon(p: &Polygon, a: f64) -> Polygon {
    Polygon::new(p.vertices().iter().map(|v| v * a).collect()).expect("a scaled polygon")
}

fn pose(p: &Pose, a: f64) -> Pose {
    Pose::new(p.x * a, p.y * a, p.theta)
}

/// `problem` with every length times `a` (weights, times, angles and tolerances as they are).
fn scaled(problem: &ContactProblem, a: f64) -> ContactProblem {
    let mut p = problem.clone();
    let mut shared: HashMap<*const Polygon, Arc<Polygon>> = HashMap::new();
    for step in &mut p.steps {
        let object = shared
            .entry(Arc::as_ptr(&step.object))
            .or_insert_with(|| Arc::new(polygon(&step.object, a)))
            .clone();
        step.object = object;
        step.pose = pose(&step.pose, a);
        for c in &mut step.contacts {
            c.point_o = Point2::from(c.point_o.coords * a);
        }
    }
    p.obstacles = p.obstacles.iter().map(|o| polygon(o, a)).collect();
    p.effector.start = pose(&p.effector.start, a);
    p.effector.max_speed = p.effector.max_speed.map(|v| v * a);
    p.solver.initial_guess = p
        .solver
        .initial_guess
        .as_ref()
        .map(|g| g.iter().map(|q| pose(q, a)).collect());
    p.solver.smoothing = p.solver.smoothing.map(|r| r * a);
    p
}

/// The power of length of the objective: the one length-dependent term's (0 when none).
fn power(problem: &ContactProblem) -> i32 {
    let powers: Vec<i32> = problem
        .cost
        .iter()
        .filter(|t| t.weight != 0.0)
        .filter_map(|t| match t.kind {
            CostKind::Proximity => Some(1),
            CostKind::Motion { .. } | CostKind::PathLength { .. } => Some(2),
            CostKind::Constant => None,
        })
        .collect();
    assert!(powers.len() <= 1, "one length-dependent cost term");
    powers.first().copied().unwrap_or(0)
}

fn solve(problem: &ContactProblem) -> ContactSolution {
    contact::solve(problem, &SolveOptions::default(), None).expect("the solve runs")
}

/// Solves `problem` at 1 and at every factor and compares (module docs).
fn same_design_in_every_unit(name: &str, problem: &ContactProblem) {
    let base = solve(problem);
    let l = ContactScale::of(problem).length;
    let p = power(problem);
    for a in FACTORS {
        let q = scaled(problem, a);
        let s = solve(&q);
        let at = format!("{name} x {a}");
        assert_eq!(s.status, base.status, "{at}: {:?}", s.reason);
        assert_eq!(s.iterations, base.iterations, "{at}: iterations");
        for (k, (e, f)) in base.effector.iter().zip(&s.effector).enumerate() {
            let d = (f.x / a - e.x)
                .abs()
                .max((f.y / a - e.y).abs())
                .max((f.theta - e.theta).abs() * l);
            assert!(d <= 1e-6 * l, "{at}: pose {k}: {e:?} vs {f:?} / {a}");
        }
        for (c, d) in base.path_length.iter().zip(&s.path_length) {
            for (u, v) in c.iter().zip(d) {
                assert!(
                    (v / a - u).abs() <= 1e-6 * l,
                    "{at}: path length {u} vs {v}"
                );
            }
        }
        // A constant term keeps its value; the length-dependent one scales as `a^p`.
        let c: f64 = problem
            .cost
            .iter()
            .filter(|t| matches!(t.kind, CostKind::Constant))
            .map(|t| t.weight)
            .sum();
        let expected = c + (base.objective - c) * a.powi(p);
        assert!(
            (s.objective - expected).abs() <= 1e-6 * expected.abs().max(a.powi(p) * 1e-3),
            "{at}: objective {} vs {expected}",
            s.objective
        );
        assert!(
            (s.max_violation - base.max_violation * a).abs() <= 1e-6 * l * a,
            "{at}: max_violation {} vs {}",
            s.max_violation,
            base.max_violation
        );
        if s.status.is_usable() {
            let check = verify::verify(&q, &s).expect("the solution fits");
            assert!(check.passed_for(&q), "{at}: {check:?}");
            // The absolute tolerance of the unscaled file would not describe the millimetre
            // copy: the check's tolerance is a length.
            assert!(
                (ContactScale::tolerance(&q) / ContactScale::tolerance(problem) - a).abs()
                    <= 1e-12 * a
            );
        }
    }
}

fn example(name: &str) -> ContactProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).expect("the example loads") {
        Problem::Contact(p) => p,
        _ => panic!("{name} is a contact problem"),
    }
}

#[test]
fn examples_give_the_same_design_in_every_unit() {
    // The fast examples of problems/ (the others take hundreds of iterations).
    for name in ["cam", "jar-1", "jar-2", "screwdriver"] {
        same_design_in_every_unit(name, &example(name));
    }
}

#[test]
fn generated_problems_give_the_same_design_in_every_unit() {
    for (family, seed) in [
        (Family::TranslateXy, 1),
        (Family::Roll, 2),
        (Family::PivotOver, 0),
    ] {
        let case = generate(family, seed);
        same_design_in_every_unit(&format!("{family:?} {seed}"), &case.problem);
    }
}

/// A triangle turned about the effector's pivot, touched at two points by an effector that
/// may only turn (`N_c = 2 > N_d = 1`), started at rest: `theta_E = theta_O` is exact, but
/// the solve does not reach it within 200 iterations from this start.
const TRIANGLE_PIVOT_REST: &str = r#"
kind = "contact"
name = "triangle on a pivot, started at rest"

[effector]
dofs = ["theta"]
max_turn_rate = 0.2

[object]
polygon = [[1.0, 0.0], [3.0, 0.0], [2.0, 1.5]]

[motion]
steps = 12
rotate = { pivot = [0.0, 0.0], angle = 1.0471975511965976 }

[[contacts]]
edge = 1
t = 0.5

[[contacts]]
edge = 2
t = 0.5

[solver]
max_iterations = 200
initial_guess = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
"#;

#[test]
fn an_iteration_cap_is_never_reported_infeasible() {
    let Problem::Contact(p) = parse_str(
        TRIANGLE_PIVOT_REST,
        Format::Toml,
        Path::new("triangle-pivot-rest.toml"),
    )
    .unwrap() else {
        panic!("a contact problem");
    };
    let s = solve(&p);
    assert_ne!(s.status, Status::Infeasible, "{:?}", s.reason);
    if s.termination.rule == StopRule::IterationLimit {
        assert_eq!(s.status, Status::NotConverged, "{:?}", s.reason);
        let reason = s.reason.as_deref().expect("a reason");
        assert!(reason.contains("from this start"), "{reason}");
        assert!(!reason.contains("not satisfiable"), "{reason}");
    } else {
        assert!(s.status.is_usable(), "{:?}: {:?}", s.termination, s.reason);
    }
    // The default start (the effector following the object) is exactly feasible.
    let mut from_default = p.clone();
    from_default.solver.initial_guess = None;
    assert_eq!(solve(&from_default).status, Status::Solved);
}
