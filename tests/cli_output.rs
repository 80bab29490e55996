//! Output folders and honest outputs through the command line (issue 12, items 5 to 8): the
//! folder lock, the removal of an earlier problem's outputs, no implicit `ipopt.opt`, Ipopt's
//! complaints kept off stdout, `export` of an unusable solution, failed figure writes, figures
//! against a very long wall in bounded time, the objective of a failed solve, names with
//! control characters, FIFO problem files and numbers too large to compute with.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn effopt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_effopt"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn read_json(path: &Path) -> serde_json::Value {
    let t = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&t).unwrap_or_else(|e| panic!("{}: {e}\n{t}", path.display()))
}

/// A contact problem that solves in a few milliseconds (N_t = 1), with a constant cost of
/// `weight` (so that its objective is `weight` at every point) and the given name.
fn quick(weight: f64, name: &str) -> String {
    format!(
        r#"kind = "contact"
name = "{name}"
[effector]
dofs = ["x", "y", "theta"]
max_speed = 1.0
max_turn_rate = 0.5
[[steps]]
object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ {{ point = [0.0, 0.5], tangent = [0.0, 1.0] }} ]
[[steps]]
pose = [0.0, 0.1, 0.0]
h = 0.5
contacts = [ {{ point = [0.0, 0.6], tangent = [0.0, 1.0] }} ]
[[cost]]
term = "constant"
weight = {weight:?}
"#
    )
}

/// Writes `text` to `dir/name` and returns the path.
fn file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// An option file that makes every Ipopt 3.11 solve fail here: PARDISO is not in Debian's build.
const PARDISO: &str =
    "# not in this Ipopt build (ma27 is: effopt loads its own libhsl.so)\nlinear_solver pardiso\n";

fn wait_until(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let t = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            panic!("effopt did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_second_solve_into_a_folder_in_use_is_refused_naming_the_lock_and_pid() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    // The square slide runs for many seconds: long enough to be in the way.
    let mut first = effopt()
        .args(["solve", "problems/square-slide.toml", "--quiet", "--out"])
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    while !out.join("problem.toml").exists() {
        assert!(
            t.elapsed() < Duration::from_secs(60),
            "the first solve never started"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let second = run(effopt()
        .args(["solve", "problems/cam.toml", "--out"])
        .arg(&out));
    let err = text(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(err.contains(".effopt.lock"), "{err}");
    assert!(err.contains(&format!("pid {}", first.id())), "{err}");
    // The second wrote nothing: the folder still holds the first problem only.
    assert_eq!(
        std::fs::read_to_string(out.join("problem.toml")).unwrap(),
        std::fs::read_to_string("problems/square-slide.toml").unwrap()
    );
    assert!(!out.join("solution.json").exists());
    let _ = Command::new("kill")
        .args(["-INT", &first.id().to_string()])
        .status();
    assert_eq!(
        wait_until(&mut first, Duration::from_secs(60)).code(),
        Some(3)
    );
    // Once the first has ended the folder is free again.
    let dir2 = tempfile::tempdir().unwrap();
    let problem = file(dir2.path(), "quick.toml", &quick(1.0, "quick"));
    let again = run(effopt().arg("solve").arg(&problem).arg("--out").arg(&out));
    assert_eq!(again.status.code(), Some(0), "{}", text(&again.stderr));
}

#[test]
fn an_earlier_problems_outputs_are_removed_and_other_files_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    for name in [
        "solution.json",
        "problem.json",
        "shard.json",
        "grasp-3.svg",
        "jaw-0.stl",
        "profile.dxf",
        "notes.txt",
    ] {
        std::fs::write(out.join(name), "earlier").unwrap();
    }
    let problem = file(dir.path(), "quick.toml", &quick(1.0, "quick"));
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(&out)
        .arg("--no-figures"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [".effopt.lock", "notes.txt", "problem.toml", "solution.json"]
    );
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "earlier"
    );
    assert_eq!(read_json(&out.join("solution.json"))["kind"], "contact");
}

#[test]
fn a_stray_ipopt_opt_in_the_working_directory_is_not_read() {
    let dir = tempfile::tempdir().unwrap();
    file(dir.path(), "ipopt.opt", PARDISO);
    let problem = file(dir.path(), "quick.toml", &quick(1.0, "quick"));
    let o = run(effopt().current_dir(dir.path()).args([
        "solve",
        "quick.toml",
        "--out",
        "out",
        "--no-figures",
    ]));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        read_json(&dir.path().join("out/solution.json"))["status"],
        "solved"
    );
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    // The same file named on purpose is read (and makes the solve fail).
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(dir.path().join("out2"))
        .arg("--no-figures")
        .arg("--ipopt-options")
        .arg(dir.path().join("ipopt.opt")));
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    assert_eq!(
        read_json(&dir.path().join("out2/solution.json"))["status"],
        "failed"
    );
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
}

#[test]
fn an_option_file_is_applied_and_its_rejected_lines_named_with_stdout_clean() {
    let dir = tempfile::tempdir().unwrap();
    // max_iter 0: Ipopt stops at the start, after 0 iterations, by its iteration cap; the
    // start passes the exact check, so the written point is `feasible` (not `solved`).
    let opts = file(dir.path(), "few.opt", "max_iter 0  # stop at once\n");
    let o = run(effopt()
        .args([
            "solve",
            "problems/square-slide.toml",
            "--no-figures",
            "--out",
        ])
        .arg(dir.path().join("few"))
        .arg("--ipopt-options")
        .arg(&opts));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = read_json(&dir.path().join("few/solution.json"));
    assert_eq!(v["status"], "feasible", "{v}");
    assert_eq!(v["iterations"], 0, "{v}");
    assert_eq!(v["termination"]["rule"], "iteration_limit", "{v}");
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    for (name, line) in [
        ("bad-type.opt", "max_iter many\n"),
        ("unknown.opt", "\n# a comment\nno_such_option 3\n"),
        ("out-of-range.opt", "tol -1\n"),
    ] {
        let opts = file(dir.path(), name, line);
        let o = run(effopt()
            .args(["solve", "problems/cam.toml", "--no-figures", "--out"])
            .arg(dir.path().join(format!("out-{name}")))
            .arg("--ipopt-options")
            .arg(&opts));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        let at = format!("{name}:{}", line.lines().count());
        assert!(err.contains(&at), "{name}: {err}");
        // Ipopt's own words reach stderr, through the error; nothing reaches stdout.
        assert!(
            err.contains("Tried to set Option") || err.contains("is not a valid setting"),
            "{name}: {err}"
        );
        assert!(o.stdout.is_empty(), "{name}: {}", text(&o.stdout));
    }
    let o = run(effopt()
        .args(["solve", "problems/cam.toml", "--out"])
        .arg(dir.path().join("missing"))
        .arg("--ipopt-options")
        .arg(dir.path().join("missing.opt")));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn a_failed_solve_writes_the_objective_at_the_written_point_and_export_refuses_it() {
    let dir = tempfile::tempdir().unwrap();
    let problem = file(dir.path(), "quick.toml", &quick(2.5, "quick"));
    let opts = file(dir.path(), "pardiso.opt", PARDISO);
    let out = dir.path().join("out");
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(&out)
        .arg("--ipopt-options")
        .arg(&opts));
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let v = read_json(&out.join("solution.json"));
    assert_eq!(v["status"], "failed", "{v}");
    // J = 2.5 J_const at every point; Ipopt's own output was 0 for a failed solve.
    assert_eq!(v["objective"].as_f64(), Some(2.5), "{v}");
    let o = run(effopt()
        .arg("export")
        .arg(out.join("solution.json"))
        .args(["--format", "stl"]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(err.contains("`failed`") && err.contains("--force"), "{err}");
    assert!(!out.join("profile.stl").exists());
    let o = run(effopt()
        .arg("export")
        .arg(out.join("solution.json"))
        .args(["--format", "stl", "--force"]));
    assert!(out.join("profile.stl").exists(), "{}", text(&o.stderr));
}

#[test]
fn a_figure_that_cannot_be_written_exits_1_and_solution_json_is_still_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("effector.svg")).unwrap();
    let problem = file(dir.path(), "quick.toml", &quick(1.0, "quick"));
    let o = run(effopt().arg("solve").arg(&problem).arg("--out").arg(&out));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("no figures") && err.contains("effector.svg"),
        "{err}"
    );
    assert_eq!(read_json(&out.join("solution.json"))["status"], "solved");
    // `render` reports the same failure the same way.
    let o = run(effopt()
        .arg("render")
        .arg(&problem)
        .arg(out.join("solution.json"))
        .arg("--out")
        .arg(&out));
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
}

/// A square held still while two contacts slide along its right and top edges (N_t = 80), and
/// a wall 1e7 long across the effector's backing.
fn tall_wall_problem() -> String {
    let n = 80;
    let mut s = String::from(
        "kind = \"contact\"\nname = \"tall wall\"\n[effector]\ndofs = [\"x\", \"y\", \"theta\"]\n",
    );
    for k in 0..=n {
        let u = k as f64 / n as f64;
        s.push_str("[[steps]]\n");
        if k == 0 {
            s.push_str("object = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]\n");
        }
        s.push_str(&format!(
            "pose = [0.0, 0.0, 0.0]\ncontacts = [{{ point = [0.5, {:?}], tangent = [0.0, 1.0] }}, {{ point = [{:?}, 0.5], tangent = [-1.0, 0.0] }}]\n",
            -0.4 + 0.8 * u,
            0.4 - 0.8 * u
        ));
    }
    s.push_str("[[obstacles]]\npolygon = [[0.7, -5e6], [0.75, -5e6], [0.75, 5e6], [0.7, 5e6]]\n");
    s
}

#[test]
fn figures_and_exports_against_a_very_long_wall_end_in_bounded_time() {
    // The effector turns by about 1e-6 rad between steps (the noise a 3-DOF solve leaves):
    // the wall mapped into the effector frame at every step gives 81 nearly parallel strips
    // 1e7 long, which cost i_overlay minutes and gigabytes unclipped.
    let dir = tempfile::tempdir().unwrap();
    let problem = file(dir.path(), "wall.toml", &tall_wall_problem());
    // A solution file of the contract's shape: a quick solve's file with the motion replaced.
    let quick_problem = file(dir.path(), "quick.toml", &quick(1.0, "quick"));
    let o = run(effopt()
        .arg("solve")
        .arg(&quick_problem)
        .arg("--no-figures")
        .arg("--out")
        .arg(dir.path().join("q")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let mut v = read_json(&dir.path().join("q/solution.json"));
    let n = 80;
    let theta: Vec<f64> = (0..=n)
        .map(|k| 1e-6 * (((k * 7919) % 13) as f64 - 6.0))
        .collect();
    // And moves by up to 6e-7 along the wall: p_E[k] = R(theta_k) [0, dy_k].
    let dy: Vec<f64> = (0..=n).map(|k| 1e-7 * ((k * 31) % 7) as f64).collect();
    let pose = |k: usize| {
        let (c, s) = (theta[k].cos(), theta[k].sin());
        [-s * dy[k], c * dy[k], theta[k]]
    };
    let to_e = |k: usize, p: [f64; 2]| {
        let [x, y, t] = pose(k);
        let (c, s) = (t.cos(), t.sin());
        let (wx, wy) = (p[0] - x, p[1] - y);
        [c * wx + s * wy, -s * wx + c * wy]
    };
    v["effector"] = serde_json::json!((0..=n).map(pose).collect::<Vec<_>>());
    v["surfaces"] = serde_json::json!([
        (0..=n)
            .map(|k| to_e(k, [0.5, -0.4 + 0.8 * k as f64 / n as f64]))
            .collect::<Vec<_>>(),
        (0..=n)
            .map(|k| to_e(k, [0.4 - 0.8 * k as f64 / n as f64, 0.5]))
            .collect::<Vec<_>>(),
    ]);
    v["path_length"] = serde_json::json!([vec![0.01; n], vec![0.01; n]]);
    let out = dir.path().join("figs");
    std::fs::create_dir(&out).unwrap();
    let solution = out.join("solution.json");
    std::fs::write(&solution, serde_json::to_string(&v).unwrap()).unwrap();
    // The numbers the file reports are the ones its motion gives (render refuses a file whose
    // numbers this problem does not reproduce).
    let o = run(effopt()
        .arg("verify")
        .arg(&problem)
        .arg(&solution)
        .arg("--json"));
    let check: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["max_violation"] = check["max_violation"]["recomputed"].clone();
    v["objective"] = check["objective"]["recomputed"].clone();
    std::fs::write(&solution, serde_json::to_string(&v).unwrap()).unwrap();
    std::fs::copy(&problem, out.join("problem.toml")).unwrap();
    let t = Instant::now();
    let mut child = effopt()
        .arg("render")
        .arg(&problem)
        .arg(&solution)
        .arg("--out")
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = wait_until(&mut child, Duration::from_secs(30));
    eprintln!(
        "render with the long wall: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    assert_eq!(status.code(), Some(0));
    for name in ["world.svg", "effector.svg", "motion.svg"] {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        roxmltree::Document::parse(&svg).unwrap();
    }
    let t = Instant::now();
    let mut child = effopt()
        .arg("export")
        .arg(&solution)
        .args(["--format", "dxf"])
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let status = wait_until(&mut child, Duration::from_secs(30));
    eprintln!(
        "export with the long wall: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    assert!(matches!(status.code(), Some(0 | 3)), "{status}");
    assert!(out.join("profile.dxf").exists());
}

#[test]
fn a_name_with_control_characters_is_escaped_in_svg_and_on_the_terminal() {
    let dir = tempfile::tempdir().unwrap();
    // TOML's \u escapes put an ESC, a BEL and markup into the name.
    let problem = file(
        dir.path(),
        "named.toml",
        &quick(1.0, "cam\\u001b[2J\\u0007 <b>&amp;\\\"x\\\""),
    );
    let out = dir.path().join("out");
    let o = run(effopt().arg("solve").arg(&problem).arg("--out").arg(&out));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(!err.contains('\u{1b}') && !err.contains('\u{7}'), "{err:?}");
    assert!(err.contains("cam\\u{1b}[2J\\u{7}"), "{err}");
    for name in ["world.svg", "effector.svg", "motion.svg"] {
        let svg = std::fs::read_to_string(out.join(name)).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{name}: {e}"));
        let title = doc
            .descendants()
            .find(|n| n.has_tag_name("title"))
            .and_then(|n| n.text())
            .unwrap();
        assert!(
            title.starts_with("cam\\u{1b}[2J\\u{7} <b>&amp;\"x\""),
            "{title}"
        );
    }
    let o = run(effopt().arg("check").arg(&problem));
    let out_text = text(&o.stdout);
    assert!(!out_text.contains('\u{1b}'), "{out_text:?}");
}

#[cfg(unix)]
#[test]
fn a_fifo_problem_file_is_read_once() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("piped.toml");
    let ok = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success();
    assert!(ok, "mkfifo failed");
    let body = quick(1.0, "piped");
    let writer = {
        let (fifo, body) = (fifo.clone(), body.clone());
        // Opening a FIFO for writing waits for its reader; the writer writes once and closes.
        std::thread::spawn(move || std::fs::write(&fifo, body).unwrap())
    };
    let out = dir.path().join("out");
    let mut child = effopt()
        .arg("solve")
        .arg(&fifo)
        .arg("--out")
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let status = wait_until(&mut child, Duration::from_secs(30));
    writer.join().unwrap();
    assert_eq!(status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(out.join("problem.toml")).unwrap(),
        body
    );
    assert_eq!(read_json(&out.join("solution.json"))["status"], "solved");
    // A device is refused before it is read.
    let dev = dir.path().join("zero.toml");
    std::os::unix::fs::symlink("/dev/zero", &dev).unwrap();
    let o = run(effopt().arg("check").arg(&dev));
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("not a regular file"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn numbers_too_large_to_compute_with_are_refused_not_written_as_null() {
    let dir = tempfile::tempdir().unwrap();
    let toml = quick(1.0, "big").replace("pose = [0.0, 0.1, 0.0]", "pose = [0.0, 1e308, 0.0]");
    let problem = file(dir.path(), "big.toml", &toml);
    let out = dir.path().join("out");
    let o = run(effopt().arg("solve").arg(&problem).arg("--out").arg(&out));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("steps[1].pose[1]") && err.contains("1e150"),
        "{err}"
    );
    assert!(!out.join("solution.json").exists());
    let json = serde_json::json!({
        "kind": "contact",
        "effector": {"dofs": ["x"]},
        "steps": [
            {"object": [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], "pose": [0.0, 0.0, 0.0],
             "contacts": [{"point": [0.0, 0.5], "tangent": [0.0, 1.0]}]},
            {"pose": [-2e200, 0.0, 0.0], "contacts": [{"point": [0.0, 0.5], "tangent": [0.0, 1.0]}]}
        ]
    });
    let problem = file(dir.path(), "big.json", &json.to_string());
    let o = run(effopt().arg("check").arg(&problem));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("steps[1].pose[0]"), "{err}");
}

/// Runs a library solve with an option Ipopt rejects, in a child process (this test binary
/// again), and checks that nothing reached the child's stdout but the test harness's lines.
#[test]
fn a_library_solve_with_a_rejected_option_prints_nothing_on_stdout() {
    if std::env::var_os("EFFOPT_STDOUT_CHILD").is_some() {
        use effopt::nlp::{EvalResult, NlpProblem, Solver, SolverError, SolverOptions};
        struct Parabola;
        impl NlpProblem for Parabola {
            fn num_variables(&self) -> usize {
                1
            }
            fn num_constraints(&self) -> usize {
                0
            }
            fn variable_bounds(&self, l: &mut [f64], u: &mut [f64]) {
                l[0] = -10.0;
                u[0] = 10.0;
            }
            fn constraint_bounds(&self, _: &mut [f64], _: &mut [f64]) {}
            fn initial_point(&self, x: &mut [f64]) {
                x[0] = 1.0;
            }
            fn objective(&mut self, x: &[f64]) -> EvalResult<f64> {
                Ok((x[0] - 3.0).powi(2))
            }
            fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> EvalResult<()> {
                g[0] = 2.0 * (x[0] - 3.0);
                Ok(())
            }
            fn constraints(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
                Ok(())
            }
            fn jacobian_structure(&self) -> Vec<(usize, usize)> {
                vec![]
            }
            fn jacobian_values(&mut self, _: &[f64], _: &mut [f64]) -> EvalResult<()> {
                Ok(())
            }
        }
        for opts in [
            SolverOptions::default().string("no_such_option", "x"),
            SolverOptions::default().integer("tol", 1),
            SolverOptions::default().string("mu_strategy", "sideways"),
        ] {
            let e = Solver::new(opts).solve(&mut Parabola, None).unwrap_err();
            assert!(matches!(e, SolverError::InvalidOption { .. }), "{e}");
            eprintln!("child error: {e}");
        }
        // A good solve afterwards: stdout is back, and Ipopt prints nothing at print_level 0.
        let r = Solver::new(SolverOptions::default())
            .solve(&mut Parabola, None)
            .unwrap();
        assert!((r.x[0] - 3.0).abs() < 1e-6);
        println!("CHILD-STDOUT-MARKER");
        return;
    }
    let o = run(Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_library_solve_with_a_rejected_option_prints_nothing_on_stdout",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("EFFOPT_STDOUT_CHILD", "1"));
    let out = text(&o.stdout);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("CHILD-STDOUT-MARKER"), "{out}");
    for word in ["Tried to set", "###", "Ipopt", "is not a valid setting"] {
        assert!(!out.contains(word), "`{word}` on stdout:\n{out}");
    }
    assert_eq!(
        err.matches("child error: Ipopt rejected").count(),
        3,
        "{err}"
    );
    assert!(err.contains("Tried to set Option: no_such_option"), "{err}");
}
