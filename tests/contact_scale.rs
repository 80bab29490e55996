//! The contact solver in `N_t` (issue 11, item 6): the pair rows grow linearly where every
//! snapshot coincides (the square slide's start), a problem too large for the limits of
//! `contact::budget` is refused at once with its size and the limit, and a stop (the flag or
//! `--time-limit`) acts while the NLP is still being built, during Ipopt's first evaluation
//! and between its iterations.

use std::path::PathBuf;
use std::process::Command;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::{Duration, Instant};

use effopt::contact::budget::{self, SizeLimits, StopCheck};
use effopt::contact::nlp::{ContactNlp, NlpSettings};
use effopt::contact::{samples, solve_with_costs, ContactError, SolveOptions};
use effopt::io::{write_problem, Format, Problem};
use effopt::nlp::{NlpProblem, Status, StopRule};

fn effopt_path() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_effopt"))
}

/// At the square slide's start every snapshot coincides (each point lies on every other
/// snapshot's edge), so every pair is within the margin: the rows must still grow linearly.
#[test]
fn pair_rows_grow_linearly_where_the_snapshots_coincide() {
    let rows = |n_t: usize| {
        let p = samples::square_slide(n_t);
        let nlp = ContactNlp::new(&p, &NlpSettings::default(), Vec::new()).unwrap();
        (nlp.num_constraints(), nlp.jacobian_structure().len())
    };
    let (m1, j1) = rows(250);
    let (m4, j4) = rows(1000);
    let (rm, rj) = (m4 as f64 / m1 as f64, j4 as f64 / j1 as f64);
    assert!((3.6..4.4).contains(&rm), "rows {m1} -> {m4}");
    assert!((3.6..4.4).contains(&rj), "Jacobian non-zeros {j1} -> {j4}");
    // And within the estimate the limits are checked against.
    let e = budget::estimate(&samples::square_slide(1000));
    assert!(m4 <= e.constraints && j4 <= e.jacobian_nonzeros, "{e:?}");
}

/// 10 000 steps (the file format's most): refused before the NLP is built, naming the size
/// and the limit.
#[test]
fn ten_thousand_steps_are_refused_at_once() {
    let p = samples::square_slide(9_999);
    let t = Instant::now();
    let e = solve_with_costs(&p, &SolveOptions::default(), Vec::new(), None).unwrap_err();
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());
    match e {
        ContactError::TooLarge { size, limit, .. } => {
            assert_eq!(size, 10_000 * 2 * 10_000);
            assert_eq!(limit, SizeLimits::default().max_pair_tests);
        }
        other => panic!("{other}"),
    }
}

/// The same through the command line, from a generated file: a usage-level error naming the
/// size and the limit, within seconds (the file is parsed and validated first).
#[test]
fn the_command_line_refuses_ten_thousand_steps_with_the_size() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("slide-10000.toml");
    let text = write_problem(
        &Problem::Contact(samples::square_slide(9_999)),
        Format::Toml,
    )
    .unwrap();
    std::fs::write(&file, text).unwrap();
    let t = Instant::now();
    let out = Command::new(effopt_path())
        .arg("solve")
        .arg(&file)
        .arg("--out")
        .arg(dir.path().join("out"))
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(
        stderr.contains("200000000") && stderr.contains("the limit is 100000000"),
        "{stderr}"
    );
    // A higher limit lets the size check pass (the refusal is the limit's, not a crash):
    // checked through the library without solving.
    let p = samples::square_slide(9_999);
    let limits = SizeLimits {
        max_pair_tests: 200_000_000,
        ..SizeLimits::default()
    };
    assert!(budget::check(&p, &limits).is_ok());
}

/// A stop flag already set when the solve starts: the solve ends while its pairs are being
/// chosen, with status `interrupted`, no iterations, and the initial guess checked exactly
/// (and said to be the initial guess, not the best feasible point).
#[test]
fn a_stop_while_the_pairs_are_chosen_ends_the_solve_honestly() {
    let p = samples::square_slide(2000);
    let options = SolveOptions {
        stop: StopCheck {
            flag: Some(Arc::new(AtomicBool::new(true))),
            deadline: None,
        },
        ..SolveOptions::default()
    };
    let t = Instant::now();
    let o = solve_with_costs(&p, &options, Vec::new(), None).unwrap();
    let s = &o.solution;
    assert_eq!(s.status, Status::Interrupted, "{:?}", s.reason);
    assert_eq!(s.iterations, 0);
    // Checked, unless its check outlasted the stop's grace: then not checked, and said so.
    assert!(s.max_violation.is_finite() || !s.checked());
    assert_eq!(s.effector.len(), 2001);
    // Stopped before any point was checked: the initial guess is written, its reason says
    // what its own exact check found, and nothing calls it the best feasible point.
    assert!(!o.best_feasible);
    let reason = s.reason.as_deref().unwrap_or_default();
    assert!(
        reason.contains("the written point passes the exact check")
            || reason.contains("exceeds the tolerance")
            || reason.contains("not checked"),
        "{reason}"
    );
    assert!(!reason.contains("best feasible"), "{reason}");
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
}

/// `--time-limit 1` on a square slide of 4 000 steps: the pairs alone take about as long as
/// the limit to choose (32 million pair tests); the solve ends with the time limit as its rule
/// and a status that matches the written point's exact check (the exact union SDF of
/// Eq. (2.2) over 4 000 coinciding snapshots, merged first: linear in `N_t`;
/// docs/contact-solver.md, "Scaling in N_t").
#[test]
fn a_time_limit_acts_while_the_problem_is_built() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("slide-4000.toml");
    let text = write_problem(
        &Problem::Contact(samples::square_slide(3_999)),
        Format::Toml,
    )
    .unwrap();
    std::fs::write(&file, text).unwrap();
    let out_dir = dir.path().join("out");
    let t = Instant::now();
    let out = Command::new(effopt_path())
        .arg("solve")
        .arg(&file)
        .arg("--out")
        .arg(&out_dir)
        .arg("--quiet")
        .arg("--no-figures")
        .args(["--time-limit", "1"])
        .output()
        .unwrap();
    let wall = t.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let text = std::fs::read_to_string(out_dir.join("solution.json"))
        .unwrap_or_else(|e| panic!("no solution.json ({e}): {stderr}"));
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["termination"]["rule"], "time_limit", "{stderr}");
    // `null` (NaN): a point whose exact check the stop cut short.
    let viol = v["max_violation"].as_f64().unwrap_or(f64::NAN);
    match v["status"].as_str().unwrap() {
        "feasible" => assert!(viol <= 1e-6, "{viol}"),
        "time_limit" => assert!(viol > 1e-6 || viol.is_nan(), "{viol}"),
        other => panic!("status {other}: {stderr}"),
    }
    assert_eq!(v["effector"].as_array().unwrap().len(), 4000);
    // The solve's own time (the limit's clock starts after the file is parsed and validated).
    let seconds = v["seconds"].as_f64().unwrap();
    assert!(seconds < 60.0, "the solve took {seconds} s");
    assert!(wall < Duration::from_secs(90), "{wall:?}");
}

/// Where every snapshot coincides (the square slide's start, the effector following the
/// object), the exact check merges the coinciding copies first
/// (`geometry::composite::merge_coinciding`): `verify` gives the same worst violation and `J_d`
/// as the union of every unmerged snapshot, and at `N_t = 2 000` a solve stopped at once
/// (whose written point is checked exactly) ends within seconds.
#[test]
fn the_exact_check_of_coinciding_snapshots_is_unchanged_and_fast() {
    use effopt::contact::verify::verify;
    use effopt::geometry::composite::{Composite, Member};
    use effopt::geometry::Pose;
    let stopped = SolveOptions {
        stop: StopCheck {
            flag: Some(Arc::new(AtomicBool::new(true))),
            deadline: None,
        },
        ..SolveOptions::default()
    };
    let p = samples::square_slide(60);
    let s = solve_with_costs(&p, &stopped, Vec::new(), None)
        .unwrap()
        .solution;
    let v = verify(&p, &s).unwrap();
    // The reference: every snapshot a member of its own, none merged.
    let e: Vec<Pose> = s.effector.clone();
    let members: Vec<Member> = (0..=60)
        .map(|j| Member {
            polygon: p.steps[j].object.clone(),
            pose: e[j].inverse().compose(&p.steps[j].pose),
            owner: j,
        })
        .collect();
    assert!(
        members.windows(2).all(|w| w[0].pose == w[1].pose || {
            let (a, b) = (w[0].pose, w[1].pose);
            (a.x - b.x).abs() < 1e-12
                && (a.y - b.y).abs() < 1e-12
                && (a.theta - b.theta).abs() < 1e-12
        }),
        "the start's snapshots coincide"
    );
    let union = Composite::new(members);
    let (mut worst, mut proximity) = (f64::NEG_INFINITY, 0.0);
    for k in 0..=60 {
        for surface in &s.surfaces {
            let d = union.signed_distance(&surface[k], Some(k)).distance;
            worst = worst.max(-d);
            proximity -= d;
        }
    }
    assert!(
        (v.non_penetration - worst).abs() <= 1e-12,
        "{} vs {worst}",
        v.non_penetration
    );
    assert!(
        (v.objective - proximity).abs() <= 1e-9,
        "{} vs {proximity}",
        v.objective
    );
    // N_t = 2 000: the check is linear in N_t where the snapshots coincide.
    let p = samples::square_slide(2000);
    let t = Instant::now();
    let o = solve_with_costs(&p, &stopped, Vec::new(), None).unwrap();
    assert_eq!(o.solution.status, Status::Interrupted);
    assert!(o.solution.max_violation.is_finite());
    let v = verify(&p, &o.solution).unwrap();
    assert!(
        v.non_penetration <= o.solution.max_violation + 1e-9,
        "{v:?}"
    );
    assert!(t.elapsed() < Duration::from_secs(15), "{:?}", t.elapsed());
}

/// A deadline (the library's `--time-limit`) that falls while the pairs are chosen, while the
/// NLP is built or Ipopt evaluates the start, and during Ipopt's iterations, at
/// `N_t = 2 000`: each solve ends with the time limit as its rule, a status matching the
/// written point's exact check, and soon after the deadline (a generous bound for a loaded
/// machine; the lateness is printed: Ipopt's factorizations, about 0.5-1.5 s of CPU each at
/// this size, are not interrupted).
#[test]
fn a_deadline_acts_in_every_phase_at_two_thousand_steps() {
    let p = samples::square_slide(2000);
    let tol = p.solver.tolerance;
    for delay in [0.2, 1.5, 4.0] {
        let t = Instant::now();
        let options = SolveOptions {
            stop: StopCheck {
                flag: None,
                deadline: Some(t + Duration::from_secs_f64(delay)),
            },
            ..SolveOptions::default()
        };
        let o = solve_with_costs(&p, &options, Vec::new(), None).unwrap();
        let late = t.elapsed().as_secs_f64() - delay;
        let s = &o.solution;
        eprintln!(
            "deadline {delay} s: {} after {} iterations, {late:.2} s late",
            s.status, s.iterations
        );
        assert_eq!(s.termination.rule, StopRule::TimeLimit, "{:?}", s.reason);
        match s.status {
            Status::Feasible => assert!(s.max_violation <= tol, "{}", s.max_violation),
            Status::TimeLimit => {
                assert!(s.max_violation > tol || !s.checked(), "{}", s.max_violation)
            }
            other => panic!("status {other}"),
        }
        assert!(late < 20.0, "{late} s late");
    }
}

/// Ctrl-C (SIGINT) through the command line at `N_t = 2 000`, 0.5 s and 3 s after the solve
/// started (the pair choice; the NLP build, the start's exact check or Ipopt's first
/// evaluation and factorization): effopt exits with 3 and a solution whose rule is
/// `interrupted`, soon after the signal (a generous bound; the lateness is printed).
#[test]
fn ctrl_c_acts_while_a_large_problem_is_built_and_first_evaluated() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("slide-2000.toml");
    let text = write_problem(&Problem::Contact(samples::square_slide(2000)), Format::Toml).unwrap();
    std::fs::write(&file, text).unwrap();
    for (n, after) in [0.5, 3.0].into_iter().enumerate() {
        let out_dir = dir.path().join(format!("out{n}"));
        let mut child = Command::new(effopt_path())
            .arg("solve")
            .arg(&file)
            .arg("--out")
            .arg(&out_dir)
            .args(["--quiet", "--no-figures"])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // The problem's copy is written just before the solve starts.
        let t = Instant::now();
        while !out_dir.join("problem.toml").exists() {
            assert!(child.try_wait().unwrap().is_none(), "effopt ended early");
            assert!(t.elapsed() < Duration::from_secs(60), "no problem.toml");
            std::thread::sleep(Duration::from_millis(10));
        }
        std::thread::sleep(Duration::from_secs_f64(after));
        let signalled = Instant::now();
        let ok = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok);
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if signalled.elapsed() > Duration::from_secs(60) {
                child.kill().unwrap();
                panic!("effopt did not stop within 60 s of SIGINT");
            }
            std::thread::sleep(Duration::from_millis(10));
        };
        let late = signalled.elapsed().as_secs_f64();
        let text = std::fs::read_to_string(out_dir.join("solution.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        eprintln!(
            "SIGINT {after} s after the start: {} after {} iterations, exit {:?}, {late:.2} s after the signal",
            v["status"], v["iterations"], status.code()
        );
        assert_eq!(v["termination"]["rule"], "interrupted", "{v}");
        assert!(
            matches!(v["status"].as_str(), Some("interrupted" | "feasible")),
            "{}",
            v["status"]
        );
        assert!(late < 20.0, "{late} s after the signal");
    }
}

/// Ipopt pushes its start 1e-2 off every bound and every slack by default. At the square
/// slide's start every pair row sits at `phi = 0`, and beyond `N_t` of about 140 a step moves
/// the contacts by less than 1e-2 of the object's radius: the push then follows the rows'
/// scale (1e-2 of a step's motion), so the first iterate's primal infeasibility is that small,
/// not 1e-2 (with 1e-2 the first solve at `N_t = 200` went to restoration at its iteration
/// 122 and ended locally infeasible; docs/benchmarks.md). Below that size Ipopt's default.
#[test]
fn the_start_is_pushed_off_its_bounds_by_the_rows_scale() {
    let first_inf_pr = |n_t: usize| {
        let mut p = samples::square_slide(n_t);
        p.solver.max_iterations = 1;
        let mut first = None;
        let mut observe = |info: &effopt::nlp::IterationInfo| {
            if info.iteration == 0 && first.is_none() {
                first = Some(info.inf_pr);
            }
            effopt::nlp::ObserverAction::Continue
        };
        solve_with_costs(&p, &SolveOptions::default(), Vec::new(), Some(&mut observe))
            .expect("solve");
        first.expect("an iteration 0")
    };
    let fine = first_inf_pr(200);
    // The push is 1e-2 of a step's motion (1 / 200 of the unit square's side, in units of
    // its radius sqrt(2) / 2: 7.1e-5); the epigraph variable and the row's slack both move
    // by it (measured 1.41e-4).
    let push = 1e-2 * (1.0 / 200.0) / (0.5 * 2f64.sqrt());
    assert!(fine > 0.0 && fine <= 2.01 * push, "N_t = 200: {fine}");
    let coarse = first_inf_pr(50);
    // Ipopt's default push, 1e-2, on each of them (measured 2e-2).
    assert!(coarse >= 1e-2 - 1e-9, "N_t = 50: {coarse}");
}

/// The default linear solver (`Choice::Auto`) is MUMPS for the square slide at `N_t = 20` (about
/// 2 000 KKT rows) and the LDLᵀ at `N_t = 200` (over 20 000), where MUMPS is several times
/// slower per iteration and cannot be stopped inside a factorization (docs/linear-solver.md).
/// Skipped in a process whose `EFFOPT_LINEAR_SOLVER` names another choice.
#[test]
fn the_default_linear_solver_follows_the_kkt_size() {
    use effopt::nlp::linear_solver::{default_choice, Choice, LinearSolver};
    if default_choice() != Choice::Auto {
        return;
    }
    let solver_at = |n_t: usize| {
        let mut p = samples::square_slide(n_t);
        p.solver.max_iterations = 1;
        let outcome =
            solve_with_costs(&p, &SolveOptions::default(), Vec::new(), None).expect("solve");
        outcome.solution.linear_solver
    };
    assert_eq!(solver_at(20), Some(LinearSolver::Mumps));
    // The library is built with the workspace; were it missing, the fallback would be MUMPS.
    assert_eq!(solver_at(200), Some(LinearSolver::Ldl));
}
