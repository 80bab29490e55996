//! The three thesis examples of Sec. 3.5 (problems/grasp-*.toml): multi-start solves, the best
//! solutions verify, and the thesis's assertion of Sec. 3.5.2: with torque robustness the
//! contacts on the square and the small hexagon spread apart compared with the plain compact
//! version.
//!
//! Run counts: Table 3.1's (195, 20, 90) NLP runs take about 150 s of single-core time; to keep
//! the project's suite within its budget on 2 shared cores, the test runs the first 24 runs of
//! the compact example, 12 of the torque-robust one and 8 of the non-convex one (runs are
//! seeded per index, so these are exactly the first runs of the full multi-start). Set
//! `EFFOPT_FULL_EXAMPLES=1` for the Table 3.1 counts.

use effopt::geometry::Pose;
use effopt::grasp::config::ObjectGrasp;
use effopt::grasp::jaws::JawSettings;
use effopt::grasp::multistart::{self, MultistartSettings, RunOutcome};
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::solution::GraspSolution;
use effopt::grasp::verify::{verify_grasp_with, VerifySettings};
use effopt::io::{load_problem, Problem};
use effopt::nlp::Status;

fn example(name: &str) -> GraspProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap() {
        Problem::Grasp(p) => p,
        other => panic!("{name} is not a grasp problem: {other:?}"),
    }
}

fn runs(problem: &GraspProblem, reduced: usize) -> usize {
    if std::env::var("EFFOPT_FULL_EXAMPLES").is_ok_and(|v| v == "1") {
        problem.restarts
    } else {
        reduced.min(problem.restarts)
    }
}

/// Solves `name` with `n` runs and checks that the reported solutions verify to `tol`.
fn solve(name: &str, reduced: usize) -> (GraspProblem, GraspSolution) {
    solve_to(name, reduced, None, true)
}

/// As [`solve`], with the length tolerance of the check given (default: the NLP's constraint
/// tolerance).
fn solve_to(
    name: &str,
    reduced: usize,
    tolerance: Option<f64>,
    check_jaws: bool,
) -> (GraspProblem, GraspSolution) {
    let p = example(name);
    let settings = MultistartSettings::default();
    let n = runs(&p, reduced);
    let outcomes: Vec<RunOutcome> = (0..n).map(|r| multistart::run(&p, r, &settings)).collect();
    let secs: f64 = outcomes.iter().map(|o| o.seconds).sum();
    let qp: f64 = outcomes.iter().map(|o| o.qp_seconds).sum();
    let geo: f64 = outcomes.iter().map(|o| o.geometry_seconds).sum();
    let mut per_run: Vec<f64> = outcomes.iter().map(|o| o.seconds).collect();
    per_run.sort_by(f64::total_cmp);
    let solved = outcomes
        .iter()
        .filter(|o| o.status == Status::Solved)
        .count();
    eprintln!(
        "{name}: {n} runs in {secs:.1} s ({:.2} runs/s), median run {:.2} s, QP {:.0}%, \
         geometry {:.0}%, solved {solved}/{n}",
        n as f64 / secs,
        per_run[n / 2],
        100.0 * qp / secs,
        100.0 * geo / secs
    );
    let infeasible_starts = outcomes.iter().filter(|o| !o.start.feasible).count();
    assert_eq!(infeasible_starts, 0, "{name}: starts not QP-feasible");
    let tol = tolerance.unwrap_or(settings.nlp.constraint_tolerance);
    let nlp_length = settings.nlp.sweep_factor * effopt::grasp::nlp::max_diameter(&p);
    let mut sol = multistart::select(&outcomes, p.keep, tol);
    let jaw_errors = multistart::attach_jaws(
        &p,
        &mut sol,
        &JawSettings {
            sweep_length: Some(nlp_length),
            ..JawSettings::default()
        },
    );
    assert!(!sol.solutions.is_empty(), "{name}: no solution");
    let best = &sol.solutions[0];
    assert!(
        best.max_violation <= tol,
        "{name}: best violates (3.3) by {}",
        best.max_violation
    );
    for (s, err) in sol.solutions.iter().zip(&jaw_errors) {
        assert!(s.status != Status::Solved || s.max_violation <= tol);
        if s.max_violation > tol {
            continue;
        }
        assert!(err.is_none(), "{name}: jaws not built: {err:?}");
        let grasps = to_grasps(s);
        let v = verify_grasp_with(
            &p,
            &grasps,
            if check_jaws { s.jaws.as_ref() } else { None },
            &VerifySettings {
                tolerance: tol.max(1e-5),
                sweep_length: Some(nlp_length),
            },
        );
        assert!(
            v.passed,
            "{name}: a reported solution fails verification: {v:?}"
        );
    }
    (p, sol)
}

fn to_grasps(s: &effopt::grasp::solution::GripperSolution) -> Vec<ObjectGrasp> {
    s.grasps
        .iter()
        .map(|g| ObjectGrasp {
            effector: Pose::from_array(g.effector),
            opening: g.opening,
            t: g.t.clone(),
        })
        .collect()
}

/// Per jaw, the distance between the extreme contacts of object `k` (object frame), summed
/// over the two jaws: how far apart the contacts on each side are.
fn spread(p: &GraspProblem, s: &effopt::grasp::solution::GripperSolution, k: usize) -> f64 {
    let o = &p.objects[k].object;
    let mut total = 0.0;
    for jaw in 0..2 {
        let pts: Vec<_> = o
            .contacts
            .iter()
            .zip(&s.grasps[k].t)
            .filter(|(c, _)| c.jaw.index() == jaw)
            .map(|(c, &t)| o.contact_point(c.edge, t))
            .collect();
        let mut d: f64 = 0.0;
        for a in &pts {
            for b in &pts {
                d = d.max((a - b).norm());
            }
        }
        total += d;
    }
    total
}

#[test]
fn compact_and_torque_robust_grippers_for_regular_polygons() {
    let (pc, compact) = solve("grasp-compact", 24);
    let (pt, torque) = solve("grasp-torque", 12);
    // Sec. 3.5.2: "the contact points on the square and small hexagon move away from each
    // other" (objects 0 and 1 of both files).
    for (k, name) in [(0, "square"), (1, "small hexagon")] {
        let a = spread(&pc, &compact.solutions[0], k);
        let b = spread(&pt, &torque.solutions[0], k);
        assert!(
            b > a,
            "{name}: contact spread {b} with torque robustness, {a} without"
        );
    }
}

/// Non-convex objects: the own-object occlusion rows measure a small offset `delta` behind each
/// contact (the NLP module docs say why), so at concave corners Eq. (3.3) holds to within
/// about `delta` (`occlusion_offset` times the largest diameter, 0.003 here), and such runs
/// are reported `not_converged`, never `solved`. The check uses that tolerance.
#[test]
fn torque_robust_gripper_for_nonconvex_objects() {
    let p = example("grasp-nonconvex");
    let s = MultistartSettings::default();
    let delta = s.nlp.occlusion_offset * effopt::grasp::nlp::max_diameter(&p);
    // The jaw polygons of steps 1-4 (Sec. 3.1.2) are built but not required to touch every
    // contact here: with non-convex objects a contact can sit where the sweeps of the other
    // objects cut the polygon of sorted contacts apart (the NLP guarantees clear contact
    // points, not a connected jaw; Sec. 3.1.2 leaves the extraction open).
    let (_, sol) = solve_to("grasp-nonconvex", 8, Some(2.0 * delta), false);
    assert!(sol.solutions[0].grasps.iter().all(|g| g.quality.is_some()));
}
