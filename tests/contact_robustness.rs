//! The contact-effector robustness Monte Carlo (`effopt::contact::robustness`) on the square
//! slide of thesis Sec. 2.5.2 with its known stationary L-shaped effector (the effector frame
//! on the object's, the surfaces the contact points themselves).

use std::sync::atomic::AtomicBool;

use effopt::contact::problem::ContactProblem;
use effopt::contact::robustness::{robustness, ContactPerturbation, ContactRobustnessReport};
use effopt::contact::solution::ContactSolution;
use effopt::io::{load_problem, Problem};

fn square_slide() -> (ContactProblem, ContactSolution) {
    stationary("problems/square-slide.toml")
}

/// The problem at `path` with a stationary effector at the world frame whose surfaces are the
/// contact points themselves (a design that keeps every contact as planned).
fn stationary(path: &str) -> (ContactProblem, ContactSolution) {
    let Problem::Contact(problem) = load_problem(path).unwrap() else {
        panic!("not a contact problem");
    };
    let n_t = problem.num_intervals();
    let n_c = problem.num_contacts();
    let surfaces: Vec<Vec<[f64; 2]>> = (0..n_c)
        .map(|i| {
            problem
                .steps
                .iter()
                .map(|s| {
                    let p = s.pose.transform_point(&s.contacts[i].point_o);
                    [p.x, p.y]
                })
                .collect()
        })
        .collect();
    let solution: ContactSolution = serde_json::from_value(serde_json::json!({
        "kind": "contact", "status": "solved", "objective": 0.0, "iterations": 0,
        "seconds": 0.0, "max_violation": 0.0,
        "effector": vec![[0.0, 0.0, 0.0]; n_t + 1],
        "path_length": vec![vec![1.0 / n_t as f64; n_t]; n_c],
        "surfaces": surfaces,
    }))
    .unwrap();
    (problem, solution)
}

fn run(p: ContactPerturbation, samples: usize, threads: usize) -> ContactRobustnessReport {
    let (problem, solution) = square_slide();
    robustness(
        &problem,
        &solution,
        &p,
        samples,
        3,
        threads,
        &AtomicBool::new(false),
    )
    .unwrap()
}

#[test]
fn the_planned_effector_keeps_every_contact_without_perturbation() {
    let none = ContactPerturbation {
        shape: 0.0,
        position: 0.0,
        rotation: 0.0,
        ..ContactPerturbation::default()
    };
    let r = run(none, 50, 2);
    assert_eq!(r.all_steps.probability, 1.0);
    for st in &r.steps {
        assert!(st.gap.max < 1e-12 && st.penetration.max < 1e-12, "{st:?}");
    }
}

#[test]
fn position_noise_opens_gaps_of_the_expected_size() {
    let p = ContactPerturbation {
        shape: 0.0,
        position: 0.01,
        rotation: 0.0,
        ..ContactPerturbation::default()
    };
    let r = run(p, 4000, 2);
    // Mid-slide both contacts lie inside an edge: each gap is max(0, X) with X normal of
    // standard deviation 0.01 * size, so its 95% quantile is 1.645 sigma.
    let sigma = 0.01 * r.size;
    let mid = &r.steps[r.steps.len() / 2];
    let expected = 1.6449 * sigma;
    assert!(
        (mid.gap.p95 - expected).abs() < 0.1 * expected,
        "p95 {} vs {expected}",
        mid.gap.p95
    );
    assert!(mid.gap.median < 0.1 * sigma, "median {}", mid.gap.median);
    assert!(r.all_steps.probability < 0.5);
    assert!(mid.penetration.p95 > 0.0);
}

#[test]
fn the_report_is_the_same_for_a_seed_whatever_the_thread_count() {
    let p = ContactPerturbation::default();
    assert_eq!(run(p, 200, 1), run(p, 200, 3));
}

#[test]
fn the_defaults_are_relative_to_the_size_the_same_in_mm_and_m_and_tell_designs_apart() {
    // The same pentagon pivot written in metres and in millimetres: the same numbers (the gaps
    // and depths times 1000).
    let report = |path: &str| {
        let (problem, solution) = stationary(path);
        robustness(
            &problem,
            &solution,
            &ContactPerturbation::default(),
            300,
            5,
            2,
            &AtomicBool::new(false),
        )
        .unwrap()
    };
    let m = report("tests/data/pent-pivot-m.toml");
    let mm = report("tests/data/pent-pivot-mm.toml");
    assert!(
        (mm.size / m.size - 1000.0).abs() < 1e-9,
        "{} {}",
        m.size,
        mm.size
    );
    assert_eq!(m.all_steps, mm.all_steps);
    for (a, b) in m.steps.iter().zip(&mm.steps) {
        assert_eq!(a.in_contact, b.in_contact);
        for (x, y) in [
            (a.gap.median, b.gap.median),
            (a.gap.p95, b.gap.p95),
            (a.penetration.p95, b.penetration.p95),
        ] {
            assert!((y - 1000.0 * x).abs() <= 1e-9 * y.abs().max(1.0), "{x} {y}");
        }
    }
    // (The stationary effector is no design of the pivot: the turning pentagon covers its
    // other steps' surface points, so no sample keeps every step.) On the square slide, where
    // it is one, the share of samples keeping every step is neither 0 nor 1 at the defaults (at
    // the gripper's noise of 0.01 it was 0.000 for every design), and per step most samples
    // keep contact.
    let slide = run(ContactPerturbation::default(), 300, 2);
    let q = slide.all_steps.probability;
    assert!(q > 0.02 && q < 0.98, "{q}");
    assert!(slide.steps.iter().all(|s| s.in_contact.probability > 0.5));
    eprintln!("every step in contact at the defaults: square slide {q:.3}");
}
