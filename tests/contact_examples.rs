//! The examples of thesis Sec. 2.5 from `problems/*.toml`: each is loaded through
//! `effopt::io::load_problem`, solved with the default options, checked with the independent
//! verifier, and its solution must show the qualitative result the thesis reports.

use effopt::contact::layout::{FreeVariable, Layout};
use effopt::contact::nlp::{ContactNlp, NlpSettings};
use effopt::contact::{self, verify, ContactOutcome, ContactProblem, SolveOptions};
use effopt::geometry::composite::{SdfSettings, Smoothing};
use effopt::io::{load_problem, parse_str, Format, Problem};
use effopt::nlp::{IpoptStatus, Status};
use nalgebra::Point2;

fn load(name: &str) -> ContactProblem {
    let path = format!("{}/problems/{name}", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap_or_else(|e| panic!("{path}: {e}")) {
        Problem::Contact(p) => p,
        _ => panic!("{path} is not a contact problem"),
    }
}

/// Loads, solves with the defaults, and asserts a usable status (`solved` or `feasible`) plus a
/// passing `verify`.
fn solve(name: &str) -> (ContactProblem, ContactOutcome) {
    solve_with(name, &SolveOptions::default())
}

/// [`solve`] with `options`.
fn solve_with(name: &str, options: &SolveOptions) -> (ContactProblem, ContactOutcome) {
    let p = load(name);
    let out = contact::solve_with_costs(&p, options, vec![], None).unwrap();
    let s = &out.solution;
    assert!(
        s.status.is_usable(),
        "{name}: {} {:?}",
        s.status,
        out.ipopt_status
    );
    let v = verify::verify(&p, s).unwrap();
    assert!(v.passed_for(&p), "{name}: {v:?}");
    (p, out)
}

/// The largest distance between two points of one surface.
fn spread(points: &[Point2<f64>]) -> f64 {
    let mut d: f64 = 0.0;
    for a in points {
        for b in points {
            d = d.max((a[0] - b[0]).hypot(a[1] - b[1]));
        }
    }
    d
}

#[test]
fn square_slide_keeps_away_from_the_object_except_at_the_contacts() {
    // The stationary L-shaped effector is feasible with phi = 0 at every contact point (it
    // touches every snapshot), J_d = 0. J_d must improve on it: the optimized surfaces keep a
    // positive distance from the other snapshots.
    let (_, out) = solve("square-slide.toml");
    let s = &out.solution;
    assert!(s.objective < -0.01, "J_d = {}", s.objective);
    let moved = s.effector.iter().map(|e| e.theta.abs()).fold(0.0, f64::max);
    assert!(moved > 1e-3, "the effector barely turns: {moved}");
}

#[test]
fn pickup_2_lifts_a_little_to_clear_the_symmetry_plane() {
    // Pure rotation (J_y = 0) crosses x = 0; with the symmetry-plane obstacle a small vertical
    // motion is needed, less than carrying a single point up with the disk (J_y = 0.018).
    let (_, out) = solve("pickup-2.toml");
    let s = &out.solution;
    assert!(
        s.objective > 1e-5 && s.objective < 0.018,
        "J_y = {}",
        s.objective
    );
    let ys: Vec<f64> = s.effector.iter().map(|e| e.y).collect();
    let travel = ys.iter().cloned().fold(f64::MIN, f64::max) - ys[0];
    assert!(travel > 1e-3 && travel < 0.6, "vertical travel {travel}");
}

#[test]
fn pickup_3_collapses_to_a_single_point_effector() {
    let (_, out) = solve("pickup-3.toml");
    let s = &out.solution;
    let d = spread(&s.surfaces[0]);
    assert!(d < 1e-2, "surface spread {d}");
    assert!(
        s.path_length[0].iter().all(|v| v.abs() < 2e-3),
        "{:?}",
        s.path_length
    );
}

#[test]
fn jar_1_is_the_straight_v() {
    // J_s: both sides straight, every step the same length 0.025, no rotation.
    let (_, out) = solve("jar-1.toml");
    let s = &out.solution;
    for side in &s.path_length {
        for v in side {
            assert!((v - 0.025).abs() < 1e-3, "{side:?}");
        }
    }
    assert!(
        s.effector
            .iter()
            .all(|e| e.theta.abs() < 1e-3 && e.x.abs() < 1e-3),
        "{:?}",
        s.effector
    );
    // Each side is straight: every point within 1e-4 of the chord through its ends.
    for side in &s.surfaces {
        let (a, b) = (side[0], side[side.len() - 1]);
        let (ux, uy) = (b[0] - a[0], b[1] - a[1]);
        let len = ux.hypot(uy);
        for p in side {
            let off = ((p[0] - a[0]) * uy - (p[1] - a[1]) * ux).abs() / len;
            assert!(off < 1e-4, "{p:?} off the chord by {off}");
        }
    }
}

#[test]
fn jar_2_converges_every_contact_point_of_side_0_to_one_point() {
    // J_s0: side 0 shrinks to a single effector point touching every lid (J_s0 = 0 is
    // feasible with vertex contacts, see problems/README.md), side 1 carries all the sliding.
    let (_, out) = solve("jar-2.toml");
    let s = &out.solution;
    assert!(s.objective < 1e-6, "J_s0 = {}", s.objective);
    let d0 = spread(&s.surfaces[0]);
    assert!(d0 < 1e-3, "side 0 spread {d0}");
    let d1 = spread(&s.surfaces[1]);
    assert!(d1 > 0.5, "side 1 spread {d1}");
    // The lid turns in the effector frame (the straight V would not turn).
    let turn = s.effector.last().unwrap().theta;
    assert!(turn.abs() > 0.3, "final effector angle {turn}");
}

#[test]
fn screwdriver_switches_the_free_variable_in_the_parallel_phase() {
    let p = load("screwdriver.toml");
    // Tangents are parallel from step 12 on: theta is free before, s_0 after (Sec. 2.5.5).
    let settings = NlpSettings {
        parameterization: contact::Parameterization::Reduced,
        ..NlpSettings::default()
    };
    let nlp = ContactNlp::new(&p, &settings, vec![]).unwrap();
    let Layout::Reduced(layout) = nlp.layout() else {
        panic!("not reduced")
    };
    let n_t = p.num_intervals();
    for k in 1..=n_t {
        let free = layout.free_variables(k);
        if k <= 12 {
            assert_eq!(free, [FreeVariable::Pose(2)], "step {k}");
        } else {
            assert!(!free.contains(&FreeVariable::Pose(2)), "step {k}: {free:?}");
        }
    }
    let (_, out) = solve("screwdriver.toml");
    let e = &out.solution.effector;
    // In the parallel phase the object keeps its orientation in the effector frame.
    let rel = |k: usize| p.steps[k].pose.theta - e[k].theta;
    for k in 13..=n_t {
        assert!((rel(k) - rel(12)).abs() < 1e-6, "step {k}");
    }
}

#[test]
fn pickup_1_has_no_vertical_motion() {
    // With the exact SDF alone Ipopt stops at a staircase (each step either turns or lifts by
    // the disk's full 0.03, J_y = 4.5e-3, ~3100 iterations): mixing the two within a step
    // crosses the flat edges of neighbouring snapshots. A smoothed first solve (SoftMin,
    // r = 0.02) connects the basins; the exact re-solve and verify decide the answer.
    let opts = SolveOptions {
        smoothed_first: Some(Smoothing::SoftMin { radius: 0.02 }),
        ..SolveOptions::default()
    };
    let (_, out) = solve_with("pickup-1.toml", &opts);
    let s = &out.solution;
    assert!(s.objective < 1e-8, "J_y = {}", s.objective);
    let y0 = s.effector[0].y;
    for e in &s.effector {
        assert!((e.y - y0).abs() < 1e-4, "{:?}", s.effector);
    }
}

#[test]
fn solved_becomes_not_converged_when_the_violation_exceeds_the_tolerance() {
    // Ipopt's own tolerances loosened so far that it reports success at the unprojected start
    // (theta = 0 everywhere, continuity violated): our own max_violation must downgrade it.
    let p = load("cam.toml");
    let loose = |name: &str| (name.to_string(), effopt::nlp::OptionValue::Num(1e3));
    let opts = SolveOptions {
        project_initial_guess: false,
        acceptance: None,
        ipopt: vec![
            loose("tol"),
            loose("constr_viol_tol"),
            loose("dual_inf_tol"),
            loose("compl_inf_tol"),
        ],
        ..SolveOptions::default()
    };
    let out = contact::solve_with_costs(&p, &opts, vec![], None).unwrap();
    assert_eq!(out.ipopt_status, IpoptStatus::SolveSucceeded);
    assert!(
        out.solution.max_violation > p.solver.tolerance,
        "{}",
        out.solution.max_violation
    );
    assert_eq!(out.solution.status, Status::NotConverged);
}

/// Every constraint and cost derivative of each example file's NLP against central
/// differences (`effopt::nlp::check`), at a perturbed initial point (off the ridges the
/// symmetric guesses sit on): full for every example, reduced for the square slide and the
/// jar openers. (Not yet for the screwdriver's reduced map, whose 3e-3 perturbation crosses a
/// free-variable switch in the degenerate phase, nor pickup 1's, where one non-penetration
/// row differs by 1.3e-4 near a union crossing: both open.)
#[test]
fn every_example_has_exact_derivatives() {
    use effopt::contact::Parameterization;
    use effopt::nlp::check::{check_problem, CheckOptions};
    use effopt::nlp::NlpProblem;
    let files = [
        "cam.toml",
        "square-slide.toml",
        "pickup-1.toml",
        "pickup-2.toml",
        "pickup-3.toml",
        "jar-1.toml",
        "jar-2.toml",
        "screwdriver.toml",
    ];
    for name in files {
        let p = load(name);
        let reducible = matches!(name, "square-slide.toml" | "jar-1.toml" | "jar-2.toml");
        let params: &[Parameterization] = if reducible {
            &[Parameterization::Full, Parameterization::Reduced]
        } else {
            &[Parameterization::Full]
        };
        // The exact SDF everywhere; the smoothed one (SdfSettings, SoftMin r = 0.02, whose rows
        // depend on every blended member's pose) in the full parameterization, except on the
        // screwdriver, where this point puts a query within the blend of a union corner (not
        // C1 there, see geometry/composite/smooth.rs; relative error 2.6e-4).
        let smooth = SdfSettings {
            smoothing: Smoothing::SoftMin { radius: 0.02 },
        };
        let runs = params
            .iter()
            .map(|&q| (q, SdfSettings::default()))
            .chain((name != "screwdriver.toml").then_some((Parameterization::Full, smooth)));
        for (param, sdf) in runs {
            let settings = NlpSettings {
                parameterization: param,
                sdf,
                ..NlpSettings::default()
            };
            let mut nlp = ContactNlp::new(&p, &settings, vec![]).unwrap();
            // A deterministic perturbation of 3e-3 (an LCG), small enough for the reduced
            // propagation to stay solvable.
            let mut seed: u64 = 7;
            let x: Vec<f64> = nlp
                .initial_x()
                .iter()
                .map(|v| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    v + 3e-3 * (2.0 * ((seed >> 11) as f64 / (1u64 << 53) as f64) - 1.0)
                })
                .collect();
            let mut g = vec![0.0; nlp.num_constraints()];
            nlp.constraints(&x, &mut g).unwrap();
            let rep = check_problem(&mut nlp, &x, &CheckOptions::default());
            assert!(rep.passed(), "{name} {param:?} {sdf:?}:\n{rep}");
        }
    }
}

/// Examples that converge end `solved` (Ipopt's tolerance and the exact check), box tipping
/// in one constraint-generation round, within a generous iteration cap (2026-12-16: box
/// tipping took 7 rounds and 451 iterations with the pair margin a fifth of the enclosing
/// radius, one round and 54 with 0.6 of it; the square slide 195).
#[test]
fn the_converging_examples_end_solved_within_a_generous_cap() {
    for (name, cap) in [
        ("box-tipping.toml", 200),
        ("box-tipping-slow.toml", 200),
        ("square-slide.toml", 400),
        // A constant cost: the first point meeting every constraint is optimal (rule
        // `feasible_point`), not a reason to run the fallbacks for hundreds of iterations.
        ("screwdriver.toml", 100),
    ] {
        let (_, out) = solve(name);
        let s = &out.solution;
        assert_eq!(
            s.status,
            Status::Solved,
            "{name}: {} {:?}",
            s.status,
            out.ipopt_status
        );
        assert!(s.iterations <= cap, "{name}: {} iterations", s.iterations);
        if name.starts_with("box-tipping") {
            assert_eq!(out.rounds, 1, "{name}: {} rounds", out.rounds);
        }
    }
}

/// The square slide starts with every snapshot coinciding (a stationary effector on a
/// stationary square): every pair row is active there and the exact rows' vertex curvature is
/// unbounded at the boundary. Its first phase, with the edge-lines rows, leaves that start and
/// the exact rows finish from its point (2026-12-17: 50 iterations in two phases, 180 with the
/// exact rows alone). The same file with 40 steps reaches the objective of the scripted
/// all-pairs formulation (`J_d <= -0.0125`; 54 iterations, where the exact rows alone took
/// 138 iterations in 300 s of wall time without leaving `J_d = 0`).
#[test]
fn square_slide_leaves_its_coinciding_start_through_the_edge_lines_phase() {
    let (_, out) = solve("square-slide.toml");
    let s = &out.solution;
    assert_eq!(
        s.status,
        Status::Solved,
        "{} {:?}",
        s.status,
        out.ipopt_status
    );
    assert!(s.objective <= -0.02525, "J_d = {}", s.objective);
    assert!(s.iterations <= 120, "{} iterations", s.iterations);
    assert_eq!(out.rounds, 2, "{} rounds", out.rounds);
    // The same file with 40 steps (the rate limits per step unchanged).
    let text = std::fs::read_to_string(format!(
        "{}/problems/square-slide.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("steps = 20", "steps = 40")
    .replace("step = 20,", "step = 40,");
    let path = std::path::Path::new("square-slide-40.toml");
    let Problem::Contact(p) = parse_str(&text, Format::Toml, path).unwrap() else {
        panic!("not a contact problem");
    };
    assert_eq!(p.num_intervals(), 40);
    let out = contact::solve_with_costs(&p, &SolveOptions::default(), vec![], None).unwrap();
    let s = &out.solution;
    assert_eq!(
        s.status,
        Status::Solved,
        "N_t = 40: {} {:?}",
        s.status,
        out.ipopt_status
    );
    assert!(verify::verify(&p, s).unwrap().passed_for(&p));
    assert!(s.objective <= -0.0125, "N_t = 40: J_d = {}", s.objective);
    assert!(s.iterations <= 150, "N_t = 40: {} iterations", s.iterations);
}
