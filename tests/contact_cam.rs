//! Validation against the analytic solution (thesis Sec. 2.5.1, Fig. 2-5): the rock-climbing
//! cam's exact effector surface is a logarithmic spiral; the trapezoidal continuity rule is
//! second order, so the error must fall about fourfold per doubling of N_t.

use effopt::contact::{self, samples, verify, Parameterization, SolveOptions};
use effopt::nlp::Status;

fn solve_cam(n_t: usize, options: &SolveOptions) -> (f64, usize) {
    let problem = samples::cam(n_t);
    let outcome = contact::solve_with_costs(&problem, options, vec![], None).expect("solves");
    let s = &outcome.solution;
    assert_eq!(s.status, Status::Solved, "N_t = {n_t}: {s:?}");
    assert_eq!(outcome.parameterization, Parameterization::Full);
    let check = verify::verify(&problem, s).unwrap();
    assert!(check.passed_within(1e-8), "N_t = {n_t}: {check:?}");
    let theta: Vec<f64> = s.effector.iter().map(|p| p.theta).collect();
    (samples::cam_error(&theta), s.iterations)
}

#[test]
fn cam_error_is_second_order() {
    let opts = SolveOptions::default();
    let errors: Vec<f64> = [10, 20, 40, 80]
        .iter()
        .map(|&n| solve_cam(n, &opts).0)
        .collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (3.5..4.6).contains(&ratio),
            "errors {errors:?}: ratio {ratio}"
        );
    }
    assert!(errors[3] < 1e-3, "errors {errors:?}");
}

#[test]
fn cam_from_an_unprojected_guess() {
    // Ipopt itself must find the continuity solution from theta = 0 everywhere.
    let opts = SolveOptions {
        project_initial_guess: false,
        ..SolveOptions::default()
    };
    let (projected, _) = solve_cam(20, &SolveOptions::default());
    let (raw, iterations) = solve_cam(20, &opts);
    assert!(iterations > 1, "{iterations}");
    // Both motions meet continuity within the problem's tolerance (1e-8), so their errors
    // against the exact spiral agree to about that.
    assert!((raw - projected).abs() < 1e-8, "{raw} vs {projected}");
}
