//! The three thesis examples of Sec. 3.5 (problems/grasp-*.toml): multi-start solves, the best
//! solutions verify, and the thesis's assertion of Sec. 3.5.2: with torque robustness the
//! contacts on the square and the small hexagon spread apart compared with the plain compact
//! version.
//!
//! Run counts: Table 3.1's, 195, 20 and 90 NLP runs (about 90 s of single-core time in all; the
//! runs of this test go one after the other in one process).

use effopt::grasp::multistart::{self, MultistartSettings, RunOutcome};
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::recheck::recheck_design;
use effopt::grasp::solution::GraspSolution;
use effopt::io::{load_problem, Problem};
use effopt::nlp::Status;

fn example(name: &str) -> GraspProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap() {
        Problem::Grasp(p) => p,
        other => panic!("{name} is not a grasp problem: {other:?}"),
    }
}

/// Solves `name` with its Table 3.1 run count and checks that the best design is usable
/// (`solved` or `feasible`, with jaws) and that every kept design passes the strict recheck.
fn solve(name: &str) -> (GraspProblem, GraspSolution) {
    let p = example(name);
    let settings = MultistartSettings::default();
    let n = p.restarts;
    let outcomes: Vec<RunOutcome> = (0..n).map(|r| multistart::run(&p, r, &settings)).collect();
    let secs: f64 = outcomes.iter().map(|o| o.seconds).sum();
    let qp: f64 = outcomes.iter().map(|o| o.qp_seconds).sum();
    let geo: f64 = outcomes.iter().map(|o| o.geometry_seconds).sum();
    let mut per_run: Vec<f64> = outcomes.iter().map(|o| o.seconds).collect();
    per_run.sort_by(f64::total_cmp);
    let count = |w: Status| outcomes.iter().filter(|o| o.status == w).count();
    let (solved, feasible) = (count(Status::Solved), count(Status::Feasible));
    eprintln!(
        "{name}: {n} runs in {secs:.1} s ({:.2} runs/s), median run {:.2} s, QP {:.0}%, \
         geometry {:.0}%, solved {solved}/{n}, feasible {feasible}/{n}",
        n as f64 / secs,
        per_run[n / 2],
        100.0 * qp / secs,
        100.0 * geo / secs
    );
    let infeasible_starts = outcomes.iter().filter(|o| !o.start.feasible).count();
    assert_eq!(infeasible_starts, 0, "{name}: starts not QP-feasible");
    let sol = multistart::select(&outcomes, p.keep);
    assert!(!sol.solutions.is_empty(), "{name}: no solution");
    let best = &sol.solutions[0];
    assert!(
        best.is_usable(),
        "{name}: best design not usable: {} {:?}",
        best.status,
        best.reason
    );
    // Every kept design passes the strict recheck of `effopt verify`: its numbers match, and
    // a usable word is never on a violated design.
    for (rank, s) in sol.solutions.iter().enumerate() {
        let check = recheck_design(&p, s, &settings.nlp).unwrap();
        assert!(
            check.mismatches.is_empty(),
            "{name}: design {}: {:?}",
            rank + 1,
            check.mismatches
        );
        if s.is_usable() {
            assert!(check.passed(), "{name}: design {}: {check:?}", rank + 1);
        }
    }
    (p, sol)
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
    let (pc, compact) = solve("grasp-compact");
    let (pt, torque) = solve("grasp-torque");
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

/// The five non-convex objects (T, M, L, U, plus) of Sec. 3.5.2, Figs. 3-14 to 3-18.
#[test]
fn torque_robust_gripper_for_nonconvex_objects() {
    let (_, sol) = solve("grasp-nonconvex");
    assert!(sol.solutions[0].grasps.iter().all(|g| g.quality.is_some()));
}
