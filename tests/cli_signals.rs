//! Interrupting `effopt solve` (issue 7): SIGINT, SIGTERM and SIGHUP stop cleanly with status
//! `interrupted` and the best iterate, a second SIGINT exits at once with 130, `--time-limit`
//! gives `time_limit`, and SIGKILL never leaves a partial solution.json nor an earlier
//! problem's solution beside the new problem.
//!
//! tests/data/hex-spin-300.toml (N_t = 300) is stopped during its set-up. The long solve is tests/data/square-slide-100.toml, the square slide with N_t = 100: with
//! MUMPS (`--linear-solver mumps`) it runs for tens of seconds in release (the default's
//! LDLᵀ solves it in about a second), so it is still running when the signal comes (the N_t = 20
//! example now solves in about 50 iterations and a fraction of a second). Signals are sent with `kill(1)`, so no extra crate is needed.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn effopt_path() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_effopt"))
}

/// The long solve's linear solver: MUMPS takes tens of seconds on [`SLOW`], where the default
/// (the LDLᵀ above 10 000 KKT rows) solves it in about a second, before a signal comes.
const LONG: [&str; 2] = ["--linear-solver", "mumps"];

/// Starts `effopt solve PROBLEM --out OUT --quiet ARGS...`, with MUMPS ([`LONG`]) unless ARGS
/// name a linear solver.
fn start(problem: &Path, out: &Path, args: &[&str]) -> Child {
    let solver: &[&str] = if args.contains(&LONG[0]) { &[] } else { &LONG };
    Command::new(effopt_path())
        .arg("solve")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(solver)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} failed");
}

/// Waits until `path` exists (the solve has started: the problem copy is written just before
/// it), at most 60 s.
fn wait_for(path: &Path, child: &mut Child) {
    let t = Instant::now();
    while !path.exists() {
        if let Some(s) = child.try_wait().unwrap() {
            panic!("effopt ended before {} appeared: {s}", path.display());
        }
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Waits for the child at most 60 s (then kills it and fails).
fn wait(child: &mut Child) -> ExitStatus {
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("effopt did not stop within 60 s");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn stderr_of(child: &mut Child) -> String {
    let mut s = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut s).unwrap();
    s
}

fn read_solution(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}\n{text}", path.display()))
}

/// Checks the contract's shape of a contact solution with N_t = 100, N_c = 2.
fn check_square_slide_solution(v: &serde_json::Value, status: &str) {
    assert_eq!(v["kind"], "contact", "{v}");
    assert_eq!(v["status"], status, "{v}");
    let effector = v["effector"].as_array().unwrap();
    assert_eq!(effector.len(), 101, "{v}");
    for pose in effector {
        let pose = pose.as_array().unwrap();
        assert_eq!(pose.len(), 3);
        assert!(pose.iter().all(|x| x.as_f64().unwrap().is_finite()));
    }
    let s = v["path_length"].as_array().unwrap();
    assert_eq!(s.len(), 2);
    assert!(s.iter().all(|c| c.as_array().unwrap().len() == 100));
    let surfaces = v["surfaces"].as_array().unwrap();
    assert_eq!(surfaces.len(), 2);
    assert!(surfaces.iter().all(|c| c.as_array().unwrap().len() == 101));
    assert!(v["iterations"].as_u64().is_some(), "{v}");
    check_numbers_or_not_checked(v);
}

/// A written point's `max_violation` and `objective` are numbers, or, for a stopped solve
/// whose exact check the stop cut short, `null` with a reason that says so.
fn check_numbers_or_not_checked(v: &serde_json::Value) {
    if v["max_violation"].is_null() {
        assert!(
            matches!(v["status"].as_str(), Some("interrupted" | "time_limit")),
            "{v}"
        );
        assert!(v["reason"].as_str().unwrap().contains("not checked"), "{v}");
    } else {
        assert!(v["max_violation"].as_f64().unwrap().is_finite(), "{v}");
        assert!(v["objective"].as_f64().unwrap().is_finite(), "{v}");
    }
}

const SLOW: &str = "tests/data/square-slide-100.toml";

#[test]
fn sigint_stops_the_solve_with_status_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = start(Path::new(SLOW), &out, &[]);
    wait_for(&out.join("problem.toml"), &mut child);
    std::thread::sleep(Duration::from_secs(1));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the solve ended too soon"
    );
    signal(&child, "-INT");
    let status = wait(&mut child);
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(3), "{err}");
    check_square_slide_solution(&read_solution(&out.join("solution.json")), "interrupted");
}

#[test]
fn sigint_in_a_batch_stops_the_batch() {
    // After the first problem is interrupted the remaining ones are not started.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = Command::new(effopt_path())
        .args(["solve", SLOW, "problems/cam.toml", "--quiet", "--out"])
        .arg(&out)
        .args(LONG)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for(
        &out.join("square-slide-100").join("problem.toml"),
        &mut child,
    );
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, "-INT");
    let status = wait(&mut child);
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(3), "{err}");
    check_square_slide_solution(
        &read_solution(&out.join("square-slide-100").join("solution.json")),
        "interrupted",
    );
    assert!(!out.join("cam").join("solution.json").exists());
}

#[test]
fn time_limit_stops_the_solve_with_status_time_limit() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = start(Path::new(SLOW), &out, &["--time-limit", "0.5"]);
    let status = wait(&mut child);
    let err = stderr_of(&mut child);
    let v = read_solution(&out.join("solution.json"));
    // Stopped by the limit: `feasible` (exit 0) when the point written passes the exact check,
    // `time_limit` (exit 3) otherwise; the rule says which limit ended it either way.
    if status.code() == Some(0) {
        check_square_slide_solution(&v, "feasible");
    } else {
        assert_eq!(status.code(), Some(3), "{err}");
        check_square_slide_solution(&v, "time_limit");
    }
    assert_eq!(v["termination"]["rule"], "time_limit", "{v}");
}

#[test]
fn a_second_sigint_exits_at_once_with_130() {
    // The first SIGINT is seen at the next Ipopt iteration; a second one sent shortly after
    // exits at once. If the solve happens to finish its iteration (and exit 3) between the
    // two signals, the attempt is repeated; at least one attempt must exit 130, and no attempt
    // may leave a partial solution.json.
    let mut got_130 = false;
    for attempt in 0..5 {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut child = start(Path::new(SLOW), &out, &[]);
        wait_for(&out.join("problem.toml"), &mut child);
        std::thread::sleep(Duration::from_millis(300));
        signal(&child, "-INT");
        std::thread::sleep(Duration::from_millis(2));
        let _ = Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status();
        let status = wait(&mut child);
        let err = stderr_of(&mut child);
        let solution = out.join("solution.json");
        match status.code() {
            Some(130) => {
                if solution.exists() {
                    read_solution(&solution);
                }
                eprintln!("exit 130 at attempt {}", attempt + 1);
                got_130 = true;
                break;
            }
            Some(3) => check_square_slide_solution(&read_solution(&solution), "interrupted"),
            other => panic!("exit {other:?}: {err}"),
        }
    }
    assert!(got_130, "no attempt exited with 130");
}

/// Every entry of `dir` but `keep`, as names.
fn others(dir: &Path, keep: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !keep.contains(&n.as_str()))
        .collect();
    v.sort();
    v
}

#[test]
fn sigkill_mid_solve_leaves_the_new_problem_alone_never_beside_an_old_solution() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    // An earlier problem's complete result, and a file that is not effopt's.
    let sentinel = "{\"kind\": \"contact\", \"status\": \"solved\", \"sentinel\": true}\n";
    std::fs::write(out.join("solution.json"), sentinel).unwrap();
    std::fs::write(out.join("world.svg"), "<svg/>").unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let mut child = start(Path::new(SLOW), &out, &[]);
    wait_for(&out.join("problem.toml"), &mut child);
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, "-KILL");
    let status = wait(&mut child);
    assert_eq!(status.code(), None, "killed by a signal");
    // The earlier outputs were removed when the solve started: what is left is the new
    // problem's copy (no solution yet), the user's file and the lock file.
    assert!(!out.join("solution.json").exists());
    assert!(!out.join("world.svg").exists());
    assert_eq!(
        std::fs::read_to_string(out.join("problem.toml")).unwrap(),
        std::fs::read_to_string(SLOW).unwrap()
    );
    // Mid-solve nothing is being written, so no temporary file is left either.
    assert_eq!(
        others(&out, &["problem.toml", "notes.txt", ".effopt.lock"]),
        Vec::<String>::new()
    );
}

#[test]
fn sigterm_and_sighup_stop_the_solve_like_sigint() {
    for sig in ["-TERM", "-HUP"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let mut child = start(Path::new(SLOW), &out, &[]);
        wait_for(&out.join("problem.toml"), &mut child);
        std::thread::sleep(Duration::from_millis(500));
        assert!(
            child.try_wait().unwrap().is_none(),
            "the solve ended too soon"
        );
        signal(&child, sig);
        let status = wait(&mut child);
        let err = stderr_of(&mut child);
        assert_eq!(status.code(), Some(3), "{sig}: {err}");
        check_square_slide_solution(&read_solution(&out.join("solution.json")), "interrupted");
    }
}

/// A small contact problem that solves in well under a second.
const QUICK: &str = r#"kind = "contact"
[effector]
dofs = ["x", "y", "theta"]
max_speed = 1.0
max_turn_rate = 0.5
[[steps]]
object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { point = [0.0, 0.5], tangent = [0.0, 1.0] } ]
[[steps]]
pose = [0.0, 0.1, 0.0]
h = 0.5
contacts = [ { point = [0.0, 0.6], tangent = [0.0, 1.0] } ]
[[cost]]
term = "proximity"
"#;

#[test]
fn sigkill_at_any_moment_leaves_the_old_or_a_complete_new_solution() {
    // Kills a short solve at increasing delays, from before the solve to after the write: the
    // solution.json seen afterwards is always the sentinel or a complete solution. A kill
    // inside the write may leave a temporary file (`.effopt-*.tmp` or `.tmp*`), never a
    // partial solution.json.
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("quick.toml");
    std::fs::write(&problem, QUICK).unwrap();
    let sentinel = "{\"kind\": \"contact\", \"status\": \"solved\", \"sentinel\": true}\n";
    let mut replaced = 0;
    for i in 0..12 {
        let out = dir.path().join(format!("out{i}"));
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("solution.json"), sentinel).unwrap();
        let mut child = start(&problem, &out, &[]);
        std::thread::sleep(Duration::from_millis(40 * i));
        let _ = child.kill();
        let _ = wait(&mut child);
        // The earlier solution is removed when the solve starts: absent, the sentinel (killed
        // before the solve started) or a complete new one.
        let text = std::fs::read_to_string(out.join("solution.json")).unwrap_or_default();
        if !text.is_empty() && text != sentinel {
            let v: serde_json::Value = serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("partial solution.json after a kill: {e}\n{text}"));
            assert_eq!(v["effector"].as_array().unwrap().len(), 2, "{v}");
            replaced += 1;
        }
        // The figures are written (atomically, each complete) after solution.json.
        for name in others(
            &out,
            &[
                "solution.json",
                "problem.toml",
                "world.svg",
                "effector.svg",
                "motion.svg",
                ".effopt.lock",
            ],
        ) {
            assert!(
                name.starts_with(".effopt-") || name.starts_with(".tmp"),
                "stray {name}"
            );
        }
    }
    eprintln!("{replaced} of 12 kills came after the new solution.json was complete");
}

/// tests/data/square-slide-100.toml with `steps` steps, written into `dir`.
fn square_slide_with(steps: usize, dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(SLOW)
        .unwrap()
        .replace("steps = 100", &format!("steps = {steps}"))
        .replace("step = 100,", &format!("step = {steps},"))
        .replace("100 steps", &format!("{steps} steps"));
    assert!(text.contains(&format!("step = {steps},")));
    let path = dir.join(format!("square-slide-{steps}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn with_the_ldl_sigint_and_the_time_limit_act_within_a_second_at_200_steps() {
    // With MUMPS one factorization at 200 steps ran for over 100 s after a SIGINT; the LDL^T
    // library polls the stop before each pivot step. Measured 0.08-0.24 s from the signal to
    // the exit (2026-12-17, load 10 on 2 cores); the bound leaves room for such load.
    let dir = tempfile::tempdir().unwrap();
    let problem = square_slide_with(200, dir.path());
    let out = dir.path().join("out");
    let mut child = start(&problem, &out, &["--linear-solver", "ldl"]);
    wait_for(&out.join("problem.toml"), &mut child);
    std::thread::sleep(Duration::from_secs(2));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the solve ended too soon"
    );
    let sent = Instant::now();
    signal(&child, "-INT");
    let status = wait(&mut child);
    let latency = sent.elapsed();
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(3), "{err}");
    let v = read_solution(&out.join("solution.json"));
    assert_eq!(v["status"], "interrupted", "{v}");
    assert_eq!(v["effector"].as_array().unwrap().len(), 201, "{v}");
    assert!(latency < Duration::from_millis(1500), "{latency:?}");

    let out = dir.path().join("out-limit");
    let started = Instant::now();
    let mut child = start(
        &problem,
        &out,
        &["--linear-solver", "ldl", "--time-limit", "1.5"],
    );
    let status = wait(&mut child);
    let took = started.elapsed();
    let err = stderr_of(&mut child);
    let v = read_solution(&out.join("solution.json"));
    assert!(matches!(status.code(), Some(0 | 3)), "{err}");
    assert_eq!(v["termination"]["rule"], "time_limit", "{v}");
    assert!(took < Duration::from_secs(3), "{took:?}");
}

/// A 300-step hexagon spin whose start is costly to check exactly (hundreds of overlapping
/// snapshots): the first seconds of its solve are set-up (the start's exact check).
const BIG: &str = "tests/data/hex-spin-300.toml";

#[test]
fn sigint_and_the_time_limit_act_within_a_second_and_a_half_during_set_up_at_300_steps() {
    // Before the stop path's exact check polled the stop, a SIGINT during this set-up took
    // 5-6 s to act; measured 1.0 s from the signal to the exit (2026-12-17, load ~12 on 2
    // cores): the polled checks' grace (`contact::exact::STOP_GRACE`, twice at most).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut child = start(Path::new(BIG), &out, &[]);
    wait_for(&out.join("problem.toml"), &mut child);
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the solve ended too soon"
    );
    let sent = Instant::now();
    signal(&child, "-INT");
    let status = wait(&mut child);
    let latency = sent.elapsed();
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(3), "{err}");
    let path = out.join("solution.json");
    let v = read_solution(&path);
    assert_eq!(v["status"], "interrupted", "{v}");
    assert_eq!(v["effector"].as_array().unwrap().len(), 301, "{v}");
    check_numbers_or_not_checked(&v);
    assert!(latency < Duration::from_millis(1500), "{latency:?}");
    eprintln!("SIGINT during set-up at 300 steps: exit {latency:?} after the signal");
    // `verify` computes what the stopped solve could not, and a `null` is no mismatch.
    let verified = Command::new(effopt_path())
        .args(["verify", BIG])
        .arg(&path)
        .arg("--json")
        .output()
        .unwrap();
    let report: serde_json::Value = serde_json::from_slice(&verified.stdout).unwrap();
    assert!(
        report["max_violation"]["recomputed"].as_f64().unwrap() > 0.1,
        "{report}"
    );
    assert_eq!(report["max_violation"]["written"], v["max_violation"]);
    assert_eq!(report["mismatches"], serde_json::json!([]), "{report}");
    assert_eq!(verified.status.code(), Some(3), "{report}");

    let out = dir.path().join("out-limit");
    let started = Instant::now();
    // Without figures: their own `--time-limit` would stop them too (exit 1, docs/limits.md).
    let mut child = start(
        Path::new(BIG),
        &out,
        &["--time-limit", "0.5", "--no-figures"],
    );
    let status = wait(&mut child);
    let took = started.elapsed();
    let err = stderr_of(&mut child);
    assert_eq!(status.code(), Some(3), "{err}");
    let v = read_solution(&out.join("solution.json"));
    assert_eq!(v["status"], "time_limit", "{v}");
    check_numbers_or_not_checked(&v);
    assert!(took < Duration::from_secs(3), "{took:?}");
}
