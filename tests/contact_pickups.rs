//! The pickups of thesis Sec. 2.5.3 (problems/pickup-*.toml) off their staircase of local
//! optima: from the effector following the disk, the pair form used to stop where a whole
//! number of steps still rise with the disk (`J_y` a multiple of `0.03^2`), and only its
//! fallbacks reached a `feasible` point after hundreds of iterations. The solve now starts from
//! the relaxed optimum (no object non-penetration rows, `contact::driver::relaxed`).

use effopt::contact::{self, verify, ContactOutcome, ContactProblem, SolveOptions};
use effopt::io::{load_problem, Problem};
use effopt::nlp::Status;

fn load(name: &str) -> ContactProblem {
    let path = format!("{}/problems/{name}", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap_or_else(|e| panic!("{path}: {e}")) {
        Problem::Contact(p) => p,
        _ => panic!("{path} is not a contact problem"),
    }
}

/// Solves with the default options and requires `solved`, a passing `verify` and at most
/// `cap` Ipopt iterations in all.
fn solved_within(name: &str, problem: &ContactProblem, cap: usize) -> ContactOutcome {
    let out = contact::solve_with_costs(problem, &SolveOptions::default(), vec![], None).unwrap();
    let s = &out.solution;
    assert_eq!(
        s.status,
        Status::Solved,
        "{name}: {} {:?} after {} iterations, objective {:e}",
        s.status,
        out.ipopt_status,
        s.iterations,
        s.objective
    );
    assert!(s.iterations <= cap, "{name}: {} iterations", s.iterations);
    let v = verify::verify(problem, s).unwrap();
    assert!(v.passed_for(problem), "{name}: {v:?}");
    out
}

/// The largest rise of the effector in one step.
fn largest_step_rise(out: &ContactOutcome) -> f64 {
    out.solution
        .effector
        .windows(2)
        .map(|w| (w[1].y - w[0].y).abs())
        .fold(0.0, f64::max)
}

/// Measured 2026-12-17: 7, 9 and 11 iterations, `J_y` 1.1e-18 and 8.93e-4, `J_s` 1.5e-16
/// (before: `feasible` after 425 and 502 iterations, pickup 3 `solved` after 87). The cap is
/// generous; the objectives are those of the best points found before, or better.
#[test]
fn the_pickups_end_solved_off_the_staircase() {
    // Pickup 1: the finger only turns (J_y = 0 is reachable).
    let out = solved_within("pickup 1", &load("pickup-1.toml"), 100);
    assert!(
        out.solution.objective <= 1e-8,
        "{:e}",
        out.solution.objective
    );
    // Pickup 2: the symmetry plane limits the turn, the rest of the lift is spread over every
    // step (no step rises with the disk by its 0.03, as on the staircase).
    let out = solved_within("pickup 2", &load("pickup-2.toml"), 100);
    assert!(
        out.solution.objective <= 8.93e-4,
        "{:e}",
        out.solution.objective
    );
    let rise = largest_step_rise(&out);
    assert!(rise < 0.015, "a step rises by {rise}");
    // Pickup 3: J_s, the path length on the finger.
    let out = solved_within("pickup 3", &load("pickup-3.toml"), 100);
    assert!(
        out.solution.objective <= 1e-8,
        "{:e}",
        out.solution.objective
    );
}

/// The relaxed solve's first obstacle rows are chosen per obstacle: on pickup 2 the ground and
/// the symmetry plane each keep their own pairs per point, so the relaxed optimum meets both in
/// its first round (2026-12-17: 1 round, 9 iterations; with one cap shared by both obstacles the
/// symmetry plane's far steps were left out and a second round made it 19). The scripted CasADi
/// formulation of issue #11 takes 13.
#[test]
fn pickup_2_meets_both_obstacles_in_one_relaxed_round() {
    let out = solved_within("pickup 2", &load("pickup-2.toml"), 12);
    assert_eq!(out.rounds, 1, "{} rounds", out.rounds);
    assert!(
        out.solution.objective <= 8.93e-4,
        "{:e}",
        out.solution.objective
    );
}

/// A relaxed optimum that fails the exact check does not end the solve: the pair form runs
/// from the initial guess. Pickup 3 with the tolerance `1e-10`: its relaxed optimum
/// (`J_s = 0`, the contact point fixed on the finger) lies `3.9e-10` inside other snapshots;
/// the pair rounds then end `solved` (2026-12-17: 12 + 89 iterations, `J_s` 1.2e-9).
#[test]
fn a_relaxed_optimum_that_penetrates_is_solved_on_by_the_pair_form() {
    let mut problem = load("pickup-3.toml");
    problem.solver.tolerance = 1e-10;
    let out = solved_within("pickup 3, tolerance 1e-10", &problem, 150);
    assert!(
        out.solution.objective <= 1e-8,
        "{:e}",
        out.solution.objective
    );
    assert!(out.solution.max_violation <= 1e-10);
}

/// `max_iterations` caps the relaxed solve and the rounds after it together, and a capped
/// solve still writes a point that `verify` accepts when one was seen.
#[test]
fn max_iterations_caps_the_relaxed_solve_and_the_rounds_together() {
    let mut problem = load("pickup-3.toml");
    problem.solver.tolerance = 1e-10;
    for cap in [1, 5, 20] {
        problem.solver.max_iterations = cap;
        let out =
            contact::solve_with_costs(&problem, &SolveOptions::default(), vec![], None).unwrap();
        let s = &out.solution;
        assert!(s.iterations <= cap, "cap {cap}: {}", s.iterations);
        assert_ne!(s.status, Status::Solved, "cap {cap}");
        if s.status.is_usable() {
            let v = verify::verify(&problem, s).unwrap();
            assert!(v.passed_for(&problem), "cap {cap}: {v:?}");
        }
    }
}
