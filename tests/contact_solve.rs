//! Solves of small problems built in code, both parameterizations, checked with the
//! independent verifier; the solution's JSON form; typed errors; the observer.

use effopt::contact::layout::LayoutError;
use effopt::contact::{
    self, samples, solution::ContactSolution, verify, ContactError, ContactOutcome,
    Parameterization, SolveOptions,
};
use effopt::geometry::Pose;
use effopt::nlp::{IterationInfo, ObserverAction, Status};

fn solve(problem: &contact::ContactProblem, param: Parameterization) -> ContactOutcome {
    let opts = SolveOptions {
        parameterization: Some(param),
        ..SolveOptions::default()
    };
    let out = contact::solve_with_costs(problem, &opts, vec![], None).expect("solves");
    assert_eq!(out.parameterization, param);
    out
}

/// Solved, and the verifier (fresh composites, no NLP code) agrees with the NLP's violations.
fn assert_solved_and_verified(problem: &contact::ContactProblem, out: &ContactOutcome) {
    let s = &out.solution;
    assert!(
        s.status.is_usable(),
        "{:?}: {} {:?}",
        problem.name,
        s.status,
        out.ipopt_status
    );
    let v = verify::verify(problem, s).unwrap();
    assert!(v.passed_for(problem), "{v:?}");
    // The solve ran on the internal problem, whose data are on a grid of 2^-36 of the object
    // radius (`contact::scale`): against the file's problem its figures differ by about that.
    let grid = 1e-10 * effopt::contact::scale::ContactScale::of(problem).length;
    assert!(
        (v.max_violation() - s.max_violation).abs() < grid,
        "{v:?} vs {}",
        s.max_violation
    );
    assert!((v.continuity - out.violations.continuity).abs() < grid);
    assert!((v.non_penetration - out.violations.non_penetration).abs() < grid);
    assert!((v.obstacles - out.violations.obstacles).abs() < grid);
    assert!((v.rates - out.violations.rates).abs() < grid);
}

#[test]
fn pickup_same_optimum_in_both_parameterizations() {
    let p = samples::pickup(10);
    let red = solve(&p, Parameterization::Reduced);
    let full = solve(&p, Parameterization::Full);
    assert_solved_and_verified(&p, &red);
    assert_solved_and_verified(&p, &full);
    let (a, b) = (red.solution.objective, full.solution.objective);
    assert!((a - b).abs() < 1e-6 * (1.0 + a.abs()), "{a} vs {b}");
    // The finger must move vertically to follow a disk that rises by 0.6 while it pivots, but
    // J_y keeps that motion small compared with the lift.
    let ys: Vec<f64> = red.solution.effector.iter().map(|e| e.y).collect();
    let travel =
        ys.iter().cloned().fold(f64::MIN, f64::max) - ys.iter().cloned().fold(f64::MAX, f64::min);
    assert!(travel < 0.6, "vertical travel {travel}");
}

#[test]
fn scoop_slide_with_a_degenerate_phase_solves_both_ways() {
    let p = samples::scoop_slide(10);
    let red = solve(&p, Parameterization::Reduced);
    assert_solved_and_verified(&p, &red);
    let full = solve(&p, Parameterization::Full);
    assert_solved_and_verified(&p, &full);
    // In the parallel phase the object keeps its orientation in the effector frame.
    let e = &red.solution.effector;
    for k in 6..=10 {
        let rel = |j: usize| p.steps[j].pose.theta - e[j].theta;
        assert!((rel(k) - rel(5)).abs() < 1e-9, "step {k}");
    }
}

#[test]
fn solution_json_has_exactly_the_contract_fields_and_round_trips() {
    // Not the cam: continuity determines its motion, so no solve runs and `linear_solver` is
    // absent (docs/problem-format.md).
    let p = samples::pickup(8);
    let s = contact::solve(&p, &SolveOptions::default(), None).unwrap();
    let text = serde_json::to_string(&s).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let obj = value.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "effector",
            "iterations",
            "kind",
            "linear_solver",
            "max_violation",
            "objective",
            "parameterization",
            "path_length",
            "residuals",
            "seconds",
            "status",
            "surfaces",
            "termination"
        ]
    );
    assert_eq!(obj["kind"], "contact");
    assert_eq!(obj["status"], "solved");
    assert_eq!(obj["parameterization"], "full");
    assert_eq!(obj["effector"].as_array().unwrap().len(), 9);
    assert_eq!(obj["path_length"][0].as_array().unwrap().len(), 8);
    assert_eq!(obj["surfaces"][0].as_array().unwrap().len(), 9);
    assert_eq!(obj["surfaces"][0][0].as_array().unwrap().len(), 2);
    let back: ContactSolution = serde_json::from_str(&text).unwrap();
    assert_eq!(back, s);
    assert!(verify::verify(&p, &back).unwrap().passed_within(1e-8));
    // Another kind is refused.
    let other = text.replace("\"contact\"", "\"grasp\"");
    assert!(serde_json::from_str::<ContactSolution>(&other).is_err());
}

#[test]
fn verify_catches_a_tampered_solution() {
    let p = samples::pickup(6);
    let mut s = contact::solve(&p, &SolveOptions::default(), None).unwrap();
    assert!(verify::verify(&p, &s).unwrap().passed_within(1e-8));
    s.path_length[0][2] += 1e-3;
    let v = verify::verify(&p, &s).unwrap();
    assert!(v.continuity > 1e-4, "{v:?}");
    s.effector.pop();
    assert!(matches!(
        verify::verify(&p, &s),
        Err(ContactError::SolutionShape { .. })
    ));
}

#[test]
fn typed_errors() {
    let mut p = samples::cam(4);
    let reduced = SolveOptions {
        parameterization: Some(Parameterization::Reduced),
        ..SolveOptions::default()
    };
    assert!(matches!(
        contact::solve(&p, &reduced, None),
        Err(ContactError::Layout(LayoutError::NoFreeVariables {
            n_d: 1,
            n_c: 1
        }))
    ));
    // An initial guess of the wrong length is refused by ContactProblem::validate, with the
    // file loader's message.
    p.solver.initial_guess = Some(vec![Pose::identity(); 3]);
    let e = contact::solve(&p, &SolveOptions::default(), None).unwrap_err();
    assert!(matches!(e, ContactError::InvalidProblem(_)));
    assert_eq!(
        e.to_string(),
        "invalid contact problem: solver.initial_guess: 3 poses given for 5 steps; expected \
         N_t + 1 = 5 effector poses [x, y, theta], one per step"
    );
    p.solver.initial_guess = None;
    let c = p.steps[2].contacts[0];
    p.steps[2].contacts.push(c);
    assert!(matches!(
        contact::solve(&p, &SolveOptions::default(), None),
        Err(ContactError::InvalidProblem { .. })
    ));
}

#[test]
fn an_observer_can_stop_the_solve() {
    let p = samples::pickup(10);
    let mut seen = 0;
    let mut stop = |info: &IterationInfo| {
        seen = info.iteration;
        if info.iteration >= 2 {
            ObserverAction::Stop
        } else {
            ObserverAction::Continue
        }
    };
    let s = contact::solve(&p, &SolveOptions::default(), Some(&mut stop)).unwrap();
    assert_eq!(s.status, Status::Interrupted);
    assert_eq!(seen, 2);
    assert_eq!(s.effector.len(), 11);
    // The stop came inside the relaxed first solve (a motion cost): the record still names
    // the Ipopt run that the stop ended, as for a stop in any other solve.
    assert!(s.linear_solver.is_some(), "{s:?}");
    assert_eq!(s.termination.ipopt.as_deref(), Some("User_Requested_Stop"));
    assert!(s.parameterization.is_some(), "{s:?}");
}
