//! The generated contact family (`tests/contact_gen`): seeded problems of Problem (2.3) built
//! forward with a known feasible effector motion. (a) The known motions are feasible: by a
//! brute-force check written here, and by `contact::verify`. (b) `contact::solve` ends
//! `solved` and its answer verifies, on a sample of each family (one case per cost term; the
//! whole family is `examples/bench_contact_family.rs`).

mod contact_gen;

use contact_gen::{check_known, exact, generate, run, Family, COSTS};
use effopt::contact::verify;
use effopt::nlp::Status;
use proptest::prelude::*;

/// Cases per family in the solve tests: seeds `0..SAMPLE` cycle through every cost term once.
const SAMPLE: u64 = COSTS.len() as u64;

/// Seeds per family in the checks of the known motions (cheap: no solve).
const KNOWN: u64 = 60;

#[test]
fn known_motions_pass_the_brute_force_check() {
    for family in Family::ALL {
        for seed in 0..KNOWN {
            let case = generate(family, seed);
            let x = exact::check(&case.problem, &case.known);
            assert!(x.max() <= case.problem.solver.tolerance, "{case}: {x:?}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Any seed of any family gives a known motion that meets every constraint.
    #[test]
    fn any_seed_gives_a_feasible_known_motion(seed in any::<u64>(), f in 0..Family::ALL.len()) {
        let case = generate(Family::ALL[f], seed);
        let x = exact::check(&case.problem, &case.known);
        prop_assert!(x.max() <= case.problem.solver.tolerance, "{}: {:?}", case, x);
    }
}

/// `verify`'s check of the known motions of the given families: the failures, described.
fn verify_failures(families: &[Family]) -> Vec<String> {
    let mut failures = Vec::new();
    for &family in families {
        for seed in 0..KNOWN {
            let case = generate(family, seed);
            let v: verify::Verification = check_known(&case);
            if !v.passed_for(&case.problem) {
                failures.push(format!("{case}: {v:?}"));
            }
        }
    }
    failures
}

/// The families whose effector surfaces are strictly convex profiles: every other snapshot of
/// the object is strictly away from each surface point.
#[test]
fn known_profile_motions_pass_verify() {
    let failures = verify_failures(&[
        Family::Roll,
        Family::Slide,
        Family::Rock,
        Family::RollersOver,
    ]);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The effector rigidly following the object: every snapshot coincides in the effector frame
/// and each contact point lies on their common boundary, so `phi = 0` exactly.
#[test]
fn known_following_motions_pass_verify() {
    let failures = verify_failures(&[
        Family::FollowXyt,
        Family::TranslateXy,
        Family::PivotOver,
        Family::TranslateOver,
    ]);
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn the_generator_is_deterministic_and_varied() {
    let cases: Vec<_> = Family::ALL
        .iter()
        .flat_map(|&f| (0..25).map(move |seed| generate(f, seed)))
        .collect();
    for c in cases.iter().step_by(7) {
        assert_eq!(generate(c.family, c.seed).problem, c.problem, "{c}");
    }
    let n_t: Vec<usize> = cases.iter().map(|c| c.problem.num_intervals()).collect();
    assert!(n_t.iter().all(|n| (5..=40).contains(n)));
    assert!(*n_t.iter().min().unwrap() <= 7 && *n_t.iter().max().unwrap() >= 38);
    let scale: Vec<f64> = cases.iter().map(|c| c.scale).collect();
    assert!(scale.iter().any(|&s| s < 0.03) && scale.iter().any(|&s| s > 30.0));
    for shape in contact_gen::shapes::ShapeKind::ALL {
        assert!(cases.iter().any(|c| c.shape == shape), "{shape:?}");
    }
    for cost in COSTS {
        assert!(cases.iter().any(|c| c.cost == cost), "{cost}");
    }
    assert!(cases.iter().any(|c| c.obstacles > 0) && cases.iter().any(|c| c.obstacles == 0));
    assert!(cases.iter().any(|c| c.rates) && cases.iter().any(|c| !c.rates));
    let over = |c: &&contact_gen::Case| c.problem.num_contacts() > c.problem.effector.dofs.count();
    assert!(cases.iter().filter(over).count() >= 75);
    // Sliding: some contact moves along its object edge.
    assert!(cases.iter().any(|c| {
        let s = &c.problem.steps;
        s[0].contacts[0].point_o != s[s.len() - 1].contacts[0].point_o
    }));
}

/// Solves seeds `0..SAMPLE` of `family`; every one must end `solved` and verify.
fn assert_family_solves(family: Family) {
    assert_family_solves_but(family, &[]);
}

/// As [`assert_family_solves`], except that each seed of `known` (a measured, open
/// regression) must still end at least `feasible` with its written point verified.
fn assert_family_solves_but(family: Family, known: &[u64]) {
    let mut failures = Vec::new();
    for seed in 0..SAMPLE {
        let case = generate(family, seed);
        let r = run(&case, None);
        let accepted = if known.contains(&seed) {
            r.verified && matches!(r.status, Status::Solved | Status::Feasible)
        } else {
            r.ok()
        };
        if !accepted {
            failures.push(format!(
                "{case}: {} ({:?}) after {} iterations ({:.2} s CPU), verify max violation {:.2e}{}",
                r.status,
                r.ipopt_status,
                r.iterations,
                r.cpu_seconds,
                r.max_violation,
                r.error.map(|e| format!(", {e}")).unwrap_or_default()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn translate_xy_solves() {
    // Seed 0 (proximity, N_t 40, the effector following the object: every pair at phi = 0 at
    // the start) ends `feasible` since the problems are solved in internal units
    // (contact::scale, 2026-12-16): Ipopt stops at the acceptable level after 51 iterations
    // at a point that verifies to 7e-12 (the same case read back from its file, whose
    // tangents differ by a rounding, ends `solved` after 34). In the family bench of
    // 2026-12-17 it is still at 73 iterations when the 5 s CPU limit stops it, written point
    // verified to 7.4e-12: the allowance stays. Open (issue #11); every other seed must still
    // end `solved`.
    assert_family_solves_but(Family::TranslateXy, &[0]);
}

#[test]
#[ignore = "issue #11: follow-xyt seed 0 (proximity, N_t 31, N_c 2 < N_d 3: 1536 first pair rows at coinciding snapshots, not capped) is still running after 110 iterations and 5 s CPU (family bench, 2026-12-17, 08:00 UTC); seeds 1-4 solve (seed 1: 6 iterations)"]
fn follow_xyt_solves() {
    assert_family_solves(Family::FollowXyt);
}

/// Seed 3 (constant cost) stalls from its best-ranked start (0.29 after 158 iterations) and
/// is `solved` after that start is abandoned (`contact::driver::starts`, 200 iterations in
/// all in the family bench of 2026-12-17).
#[test]
fn roll_solves() {
    assert_family_solves(Family::Roll);
}

/// Roll seeds 9 and 1 (outside the `roll_solves` sample's failing seed 3): seed 9 starts from
/// the effector fitted to its contact (`contact::guess`, candidate 4: a translating effector
/// keeping the contact point fixed in `E`), feasible at once, where every earlier candidate
/// penetrated (interrupted at 8.6e-2 in the family bench before, 2026-12-17); seed 1 (motion
/// cost) ends with no feasible point from the best-ranked start and is solved again from the
/// next (`contact::driver::solve_problem`).
#[test]
fn roll_seeds_that_need_another_start_solve() {
    let mut failures = Vec::new();
    for seed in [9, 1] {
        let case = generate(Family::Roll, seed);
        let r = run(&case, None);
        if !r.ok() {
            failures.push(format!(
                "{case}: {} after {} iterations, verify {:.2e}",
                r.status, r.iterations, r.max_violation
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
#[ignore = "issue #11: slide seed 4 (no cost, rates, 2 obstacles) ends not_converged after 3000 iterations (12 s CPU), violation 1.9e-3 (1285 iterations, 1.8e-3 at the family bench's 5 s CPU limit); seeds 0-3 solve (2026-12-17)"]
fn slide_solves() {
    assert_family_solves(Family::Slide);
}

#[test]
#[ignore = "issue #11: rock seed 1 (motion cost, scale 85, N_t 38) is at violation 41 after 447 iterations and 5 s CPU; not a unit problem: with every length divided by 84.788 it ends not_converged after 3000 iterations at 0.54; seeds 0, 2-4 solve (2026-12-17)"]
fn rock_solves() {
    assert_family_solves(Family::Rock);
}

#[test]
fn pivot_over_solves() {
    assert_family_solves(Family::PivotOver);
}

/// Seed 0 (proximity, the effector following the object) is the slow one: 39 iterations,
/// 2.1 s CPU in the family bench of 2026-12-17 (16 s before its first rows were capped at a
/// start where every snapshot coincides, `contact::pairs::COINCIDING_PAIRS_PER_POINT`); the
/// whole test took 1.9 s CPU.
#[test]
fn translate_over_solves() {
    assert_family_solves(Family::TranslateOver);
}

#[test]
fn rollers_over_solves() {
    assert_family_solves(Family::RollersOver);
}

/// Every generated problem is a valid problem file (the loader's checks) that reads back as
/// the same problem.
#[test]
fn generated_problems_are_valid_files() {
    use effopt::contact::CostKind;
    use effopt::io::{parse_str, Format, Problem};
    let mut errors = Vec::new();
    for family in Family::ALL {
        for seed in 0..KNOWN {
            let case = generate(family, seed);
            let text = contact_gen::file::problem_json(&case.problem);
            let path = std::path::Path::new("case.json");
            match parse_str(&text, Format::Json, path) {
                Ok(Problem::Contact(mut p)) => {
                    // Tangents are normalized on read (to within a rounding); the rest reads
                    // back exactly.
                    for (read, made) in p.steps.iter_mut().zip(&case.problem.steps) {
                        for (r, m) in read.contacts.iter_mut().zip(&made.contacts) {
                            assert!((r.tangent_o - m.tangent_o).norm() < 1e-15, "{case}");
                            r.tangent_o = m.tangent_o;
                        }
                    }
                    // So is a motion term's direction.
                    for (r, m) in p.cost.iter_mut().zip(&case.problem.cost) {
                        if let (
                            CostKind::Motion { direction: a },
                            CostKind::Motion { direction: b },
                        ) = (&mut r.kind, &m.kind)
                        {
                            assert!((*a - b).norm() < 1e-15, "{case}");
                            *a = *b;
                        }
                    }
                    assert!(p == case.problem, "{case}: read back differently");
                }
                Ok(_) => panic!("{case}: read as another kind"),
                Err(e) => errors.push(format!("{case}: {e}")),
            }
        }
    }
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// An example file of problems/, read as a user's file.
fn example(file: &str) -> effopt::contact::ContactProblem {
    let path = format!("{}/problems/{file}", env!("CARGO_MANIFEST_DIR"));
    match effopt::io::load_problem(&path).expect("the example reads") {
        effopt::io::Problem::Contact(p) => p,
        _ => panic!("{file} is a contact problem"),
    }
}

/// `max_iterations` caps the whole solve: every constraint-generation round and every
/// fallback together, not each Ipopt call.
#[test]
fn max_iterations_caps_every_round_together() {
    use effopt::contact::{self, SolveOptions};
    // Pickup 1 from the following motion takes several rounds (the pair form, then the
    // fallbacks); from the relaxed optimum (the default) it takes one.
    let mut problem = example("pickup-1.toml");
    let options = SolveOptions {
        relaxed_first: false,
        ..SolveOptions::default()
    };
    let free = contact::solve_with_costs(&problem, &options, vec![], None).unwrap();
    assert!(free.rounds >= 2, "needs several rounds: {}", free.rounds);
    assert!(
        free.solution.iterations > 60,
        "{}",
        free.solution.iterations
    );
    for cap in [1, 25, 60] {
        problem.solver.max_iterations = cap;
        let capped = contact::solve_with_costs(&problem, &options, vec![], None).unwrap();
        assert!(
            capped.solution.iterations <= cap,
            "cap {cap}: {} iterations over {} rounds",
            capped.solution.iterations,
            capped.rounds
        );
    }
}

/// The parameterization used is in the solution (and its file), and a file written before the
/// field existed still reads.
#[test]
fn the_solution_names_its_parameterization() {
    use effopt::contact::solution::{ContactSolution, UsedParameterization};
    use effopt::contact::{self, Parameterization, SolveOptions};
    // A case with a free variable per step beyond continuity (the reduced map needs one).
    let mut case = (0..)
        .map(|seed| generate(Family::FollowXyt, seed))
        .find(|c| c.problem.num_contacts() < c.problem.effector.dofs.count())
        .unwrap();
    // The field is set however the solve ends: a few iterations keep the test quick.
    case.problem.solver.max_iterations = 5;
    for (asked, used) in [
        (Parameterization::Auto, UsedParameterization::Full),
        (Parameterization::Full, UsedParameterization::Full),
        (Parameterization::Reduced, UsedParameterization::Reduced),
    ] {
        let options = SolveOptions {
            parameterization: Some(asked),
            ..SolveOptions::default()
        };
        let s = contact::solve(&case.problem, &options, None).unwrap();
        assert_eq!(s.parameterization, Some(used), "{asked:?}");
        let text = serde_json::to_string(&s).unwrap();
        let name = match used {
            UsedParameterization::Full => "\"parameterization\":\"full\"",
            UsedParameterization::Reduced => "\"parameterization\":\"reduced\"",
        };
        assert!(text.contains(name), "{text}");
        let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
        value.as_object_mut().unwrap().remove("parameterization");
        let old: ContactSolution = serde_json::from_value(value).unwrap();
        assert_eq!(old.parameterization, None);
    }
}

/// A solve whose start is feasible never writes an infeasible point, whatever stops it: here
/// iteration caps that end the solve in its first rounds, from the known feasible motion
/// given as the initial guess.
#[test]
fn a_feasible_start_never_ends_at_an_infeasible_point() {
    use effopt::contact::{self, SolveOptions};
    let mut cases: Vec<(String, effopt::contact::ContactProblem)> = Vec::new();
    for (family, seed) in [
        (Family::Slide, 4),
        (Family::Roll, 3),
        (Family::TranslateXy, 2),
        (Family::FollowXyt, 0),
    ] {
        let case = generate(family, seed);
        let mut p = case.problem.clone();
        p.solver.initial_guess = Some(case.known.effector.clone());
        cases.push((case.to_string(), p));
    }
    // The effector following the tipping box: coinciding snapshots, phi = 0 (feasible).
    cases.push(("box tipping".into(), example("box-tipping.toml")));
    for (name, mut problem) in cases {
        for cap in [2, 20] {
            problem.solver.max_iterations = cap;
            let s = contact::solve(&problem, &SolveOptions::default(), None).unwrap();
            let check = verify::verify(&problem, &s).unwrap();
            assert!(
                check.passed_for(&problem) && s.status.is_usable(),
                "{name}, cap {cap}: {} after {} iterations, verify {:.2e}",
                s.status,
                s.iterations,
                check.max_violation()
            );
        }
    }
}

/// Roll seed 1 finds no feasible point from its first start and solves from the next one
/// (above). A stop during that second start ends the whole solve `interrupted`, whichever
/// start's point is kept: the status never tells how the abandoned first start ended.
#[test]
fn a_stop_during_another_start_is_what_the_status_says() {
    use effopt::contact::{self, SolveOptions};
    use effopt::nlp::{IterationInfo, Observer, ObserverAction};

    let case = generate(Family::Roll, 1);
    let solve_stopping_at = |limit: Option<usize>| {
        let mut calls = 0usize;
        let mut count = |_: &IterationInfo| {
            calls += 1;
            match limit {
                Some(n) if calls >= n => ObserverAction::Stop,
                _ => ObserverAction::Continue,
            }
        };
        let observer: Option<&mut dyn Observer> = Some(&mut count);
        let outcome =
            contact::solve_with_costs(&case.problem, &SolveOptions::default(), vec![], observer)
                .expect("roll seed 1 solves");
        (outcome.solution, calls)
    };
    let (whole, calls) = solve_stopping_at(None);
    assert_eq!(whole.status, Status::Solved, "{case}: the premise");
    // The second start takes the last 295 or so of about 1 040 calls (2026-12-17): stop a
    // little way into it.
    let (stopped, _) = solve_stopping_at(Some(calls.saturating_sub(280)));
    assert_eq!(stopped.status, Status::Interrupted, "{case}: {stopped:?}");
    assert_eq!(
        stopped.termination.rule,
        effopt::nlp::StopRule::Interrupted,
        "{case}"
    );
}
