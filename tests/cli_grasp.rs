//! Grasp design through the binary: the multi-start's result does not depend on the number of
//! worker processes, shards merge into exactly the single-machine result, and `verify`,
//! `render` and `export` work on it.

use std::os::unix::process::CommandExt;
use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// Two objects of the torque-robust example, 4 runs, keep 2.
fn small_problem(dir: &Path) -> std::path::PathBuf {
    let text = std::fs::read_to_string("problems/grasp-torque.toml").unwrap();
    let head = &text[..text.find("[[objects]]").unwrap()];
    let objects: Vec<&str> = text.split("[[objects]]").skip(1).take(2).collect();
    let text = format!("{head}[[objects]]{}[[objects]]{}", objects[0], objects[1])
        .replace("restarts = 20", "restarts = 4")
        .replace("keep = 5", "keep = 2");
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The solution without its timing field.
fn without_seconds(path: &Path) -> Value {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    v
}

#[test]
fn jobs_and_shards_give_the_same_result() {
    let dir = tempfile::tempdir().unwrap();
    let problem = small_problem(dir.path());
    let solve = |out: &str, extra: &[&str]| {
        let o = effopt()
            .arg("solve")
            .arg(&problem)
            .arg("--out")
            .arg(dir.path().join(out))
            .args(["--quiet", "--no-figures"])
            .args(extra)
            .output()
            .unwrap();
        assert!(matches!(o.status.code(), Some(0) | Some(3)), "{o:?}");
    };
    solve("one", &["--jobs", "1"]);
    solve("two", &["--jobs", "2"]);
    solve("s0", &["--jobs", "1", "--shard", "0/2"]);
    solve("s1", &["--jobs", "2", "--shard", "1/2"]);
    effopt()
        .arg("merge")
        .arg(dir.path().join("s0"))
        .arg(dir.path().join("s1"))
        .arg("--out")
        .arg(dir.path().join("merged"))
        .arg("--quiet")
        .assert()
        .success();
    let one = without_seconds(&dir.path().join("one/solution.json"));
    assert_eq!(one["kind"], "grasp");
    assert_eq!(one["runs"], 4);
    let kept = one["solutions"].as_array().unwrap();
    assert!(!kept.is_empty() && kept.len() <= 2, "{one}");
    assert_eq!(kept[0]["grasps"].as_array().unwrap().len(), 2);
    assert_eq!(kept[0]["jaws"].as_array().unwrap().len(), 2);
    assert_eq!(one, without_seconds(&dir.path().join("two/solution.json")));
    assert_eq!(
        one,
        without_seconds(&dir.path().join("merged/solution.json"))
    );
    // A shard alone reports only its runs.
    assert_eq!(
        without_seconds(&dir.path().join("s0/solution.json"))["runs"],
        2
    );
}

#[test]
fn merge_refuses_an_incomplete_set_of_shards() {
    let dir = tempfile::tempdir().unwrap();
    let problem = small_problem(dir.path());
    effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(dir.path().join("s0"))
        .args(["--quiet", "--no-figures", "--jobs", "1", "--shard", "0/4"])
        .output()
        .unwrap();
    let o = effopt()
        .arg("merge")
        .arg(dir.path().join("s0"))
        .arg("--out")
        .arg(dir.path().join("merged"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("missing"),
        "{o:?}"
    );
    assert!(!dir.path().join("merged/solution.json").exists());
}

#[test]
fn a_grasp_solution_verifies_renders_and_exports() {
    let dir = tempfile::tempdir().unwrap();
    let problem = small_problem(dir.path());
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--jobs", "2"])
        .output()
        .unwrap();
    assert!(matches!(o.status.code(), Some(0) | Some(3)), "{o:?}");
    assert!(out.join("grasp-1.svg").exists());
    let v = effopt()
        .arg("verify")
        .arg(&problem)
        .arg(out.join("solution.json"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&v.stdout);
    assert!(
        text.contains("gripper 1 (") && text.contains("contact clearance"),
        "{text}"
    );
    if o.status.code() == Some(0) {
        assert_eq!(v.status.code(), Some(0), "{text}");
    }
    // Exit 0 when the jaws pass their check, 3 when not; the files are written either way.
    let e = effopt()
        .arg("export")
        .arg(out.join("solution.json"))
        .args(["--format", "dxf"])
        .output()
        .unwrap();
    assert!(matches!(e.status.code(), Some(0) | Some(3)), "{e:?}");
    assert!(out.join("jaw-0.dxf").exists() && out.join("jaw-1.dxf").exists());
}

/// The process ids of `pid`'s children whose command line is an effopt worker.
fn worker_children(pid: u32) -> Vec<u32> {
    let list =
        std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children")).unwrap_or_default();
    list.split_whitespace()
        .filter_map(|c| c.parse::<u32>().ok())
        .filter(|c| {
            std::fs::read(format!("/proc/{c}/cmdline"))
                .is_ok_and(|b| b.split(|&x| x == 0).any(|arg| arg == b"worker"))
        })
        .collect()
}

/// Waits (at most 60 s) until `pid` has `n` worker children, and returns them.
fn wait_for_workers(pid: u32, n: usize) -> Vec<u32> {
    let clock = std::time::Instant::now();
    loop {
        let workers = worker_children(pid);
        if workers.len() >= n {
            return workers;
        }
        assert!(
            clock.elapsed().as_secs() < 60,
            "no {n} worker processes appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
}

/// `effopt solve PROBLEM --out OUT --jobs 2 --no-figures` in its own process group (so that a
/// signal can go to the group, as a terminal's Ctrl-C does), stderr captured.
fn spawn_solve(problem: &Path, out: &Path) -> std::process::Child {
    std::process::Command::new(env!("CARGO_BIN_EXE_effopt"))
        .arg("solve")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .args(["--jobs", "2", "--no-figures"])
        .stderr(std::process::Stdio::piped())
        .process_group(0)
        .spawn()
        .unwrap()
}

/// Issue #7: in a multi-start, a run that fails is counted and reported, and the others carry
/// on. A worker process is killed (SIGKILL) while it holds a run: that run is reported failed
/// with its reason, a fresh worker takes the remaining runs, and the result is written.
#[test]
fn a_killed_worker_counts_its_run_as_failed_and_the_others_carry_on() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(small_problem(dir.path()))
        .unwrap()
        .replace("restarts = 4", "restarts = 8");
    let problem = dir.path().join("kill.toml");
    std::fs::write(&problem, text).unwrap();
    let out = dir.path().join("out");
    let child = spawn_solve(&problem, &out);
    // Each worker is handed a run as soon as it starts, so a worker killed at once dies
    // holding one.
    let victim = wait_for_workers(child.id(), 1)[0];
    let killed = std::process::Command::new("kill")
        .args(["-KILL", &victim.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("8 of 8 runs done") && stderr.contains("| 1 failed,"),
        "{stderr}"
    );
    assert!(
        stderr.contains("failed: the worker process died"),
        "the failed run's reason is reported: {stderr}"
    );
    let solution: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    assert_eq!(solution["runs"], 8);
    assert!(
        !solution["solutions"].as_array().unwrap().is_empty(),
        "the other runs' grippers are reported"
    );
}

/// `--time-limit` on a multi-start: no run starts after the limit, the runs done are written,
/// the summary and the file (`"stopped": "time_limit"`) say so, and the exit status is 3 even
/// when the best design of the runs done is usable (not every run asked for was done).
#[test]
fn a_time_limit_stops_the_multistart_and_keeps_the_runs_done() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let output = effopt()
        .arg("solve")
        .arg("problems/grasp-compact.toml")
        .arg("--out")
        .arg(&out)
        .args(["--jobs", "2", "--no-figures", "--time-limit", "0.5"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("stopped early: time limit"), "{stderr}");
    let solution: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    assert_eq!(solution["stopped"], "time_limit", "{solution}");
    assert_eq!(output.status.code(), Some(3), "{stderr}");
    let runs = solution["runs"].as_u64().unwrap();
    assert!((1..195).contains(&runs), "{runs} runs done");
    assert!(
        stderr.contains(&format!("{runs} of 195 runs done")),
        "{stderr}"
    );
}

/// Ctrl-C (SIGINT) on a multi-start: the runs under way finish and the result so far is
/// written, with exit status 3. The signal goes to the whole process group, as a terminal's
/// Ctrl-C does, so the workers receive it too: they must not die of it (no failed run).
#[test]
fn sigint_stops_the_multistart_and_keeps_the_runs_done() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let child = spawn_solve(Path::new("problems/grasp-compact.toml"), &out);
    wait_for_workers(child.id(), 2);
    std::thread::sleep(std::time::Duration::from_millis(500));
    let sent = std::process::Command::new("kill")
        .args(["-INT", "--", &format!("-{}", child.id())])
        .status()
        .unwrap();
    assert!(sent.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("stopped early: interrupted"), "{stderr}");
    assert!(
        stderr.contains("| 0 failed,"),
        "the runs under way finished: {stderr}"
    );
    let solution: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    assert!(solution["runs"].as_u64().unwrap() < 195);
}

/// The first two objects of the compact example (fixed preload, no wrench), 3 runs, keep 3,
/// with every length times `length` and the preload times `preload`.
fn scaled_problem(dir: &Path, name: &str, length: f64, preload: f64) -> std::path::PathBuf {
    let text = std::fs::read_to_string("problems/grasp-compact.toml").unwrap();
    let mut v: toml::Table = text.parse().unwrap();
    v["restarts"] = toml::Value::Integer(3);
    v["keep"] = toml::Value::Integer(3);
    v["objects"].as_array_mut().unwrap().truncate(2);
    let scale_point = |p: &mut toml::Value| {
        for c in p.as_array_mut().unwrap().iter_mut().take(2) {
            *c = toml::Value::Float(c.as_float().unwrap() * length);
        }
    };
    let f = v["preload"].as_float().unwrap();
    v["preload"] = toml::Value::Float(f * preload);
    for o in v["objects"].as_array_mut().unwrap() {
        for p in o["polygon"].as_array_mut().unwrap() {
            scale_point(p);
        }
        scale_point(&mut o["pose"]);
    }
    let path = dir.join(name);
    std::fs::write(&path, toml::to_string(&v).unwrap()).unwrap();
    path
}

fn solve_json(problem: &Path, out: &Path) -> (Option<i32>, Value) {
    let o = effopt()
        .arg("solve")
        .arg(problem)
        .arg("--out")
        .arg(out)
        .args(["--quiet", "--no-figures", "--jobs", "1"])
        .output()
        .unwrap();
    let v =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    (o.status.code(), v)
}

/// The same problem in two units (`length` apart) gives the same designs scaled: statuses,
/// costs and runs equal, iterations within a few, poses and openings times `length`.
fn assert_same_scaled(a: &Value, b: &Value, length: f64) {
    let (da, db) = (
        a["solutions"].as_array().unwrap(),
        b["solutions"].as_array().unwrap(),
    );
    assert_eq!(da.len(), db.len(), "{a}\n{b}");
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * x.abs().max(y.abs()) + 1e-9;
    for (x, y) in da.iter().zip(db) {
        assert_eq!(x["run"], y["run"]);
        assert_eq!(x["status"], y["status"]);
        assert_eq!(x["complete"], y["complete"]);
        let (cx, cy) = (x["cost"].as_f64().unwrap(), y["cost"].as_f64().unwrap());
        assert!(close(cx, cy), "cost {cx} vs {cy}");
        let (ix, iy) = (
            x["iterations"].as_i64().unwrap(),
            y["iterations"].as_i64().unwrap(),
        );
        assert!((ix - iy).abs() <= 3, "iterations {ix} vs {iy}");
        for (gx, gy) in x["grasps"]
            .as_array()
            .unwrap()
            .iter()
            .zip(y["grasps"].as_array().unwrap())
        {
            let o = gx["opening"].as_f64().unwrap();
            assert!(close(o * length, gy["opening"].as_f64().unwrap()));
            for c in 0..2 {
                let (px, py) = (
                    gx["effector"][c].as_f64().unwrap(),
                    gy["effector"][c].as_f64().unwrap(),
                );
                assert!(
                    (px * length - py).abs() <= 1e-6 * o * length,
                    "{px} vs {py}"
                );
            }
            let (tx, ty) = (
                gx["effector"][2].as_f64().unwrap(),
                gy["effector"][2].as_f64().unwrap(),
            );
            assert!((tx - ty).abs() <= 1e-6, "{tx} vs {ty}");
        }
    }
}

/// The same parts in cm and in mm give the same gripper, scaled (issue: cost 512 against
/// 9.36 before the internal units).
#[test]
fn millimetres_and_centimetres_give_the_same_scaled_design() {
    let dir = tempfile::tempdir().unwrap();
    let cm = scaled_problem(dir.path(), "cm.toml", 1.0, 1.0);
    let mm = scaled_problem(dir.path(), "mm.toml", 10.0, 1.0);
    let (ca, a) = solve_json(&cm, &dir.path().join("cm"));
    let (cb, b) = solve_json(&mm, &dir.path().join("mm"));
    assert_eq!(ca, cb);
    assert_same_scaled(&a, &b, 10.0);
}

/// Preload times 25 (the thesis: scaling the preload does not change feasibility) gives the
/// same design.
#[test]
fn preload_times_25_gives_the_same_design() {
    let dir = tempfile::tempdir().unwrap();
    let one = scaled_problem(dir.path(), "one.toml", 1.0, 1.0);
    let many = scaled_problem(dir.path(), "many.toml", 1.0, 25.0);
    let (ca, a) = solve_json(&one, &dir.path().join("one"));
    let (cb, b) = solve_json(&many, &dir.path().join("many"));
    assert_eq!(ca, cb);
    assert_same_scaled(&a, &b, 1.0);
}

/// A run ended by the stall detector's plateau rule is `feasible` (a usable point that did
/// not meet Ipopt's tolerance), never `solved`; only `Solve_Succeeded` is.
#[test]
fn a_grasp_run_stopped_by_the_plateau_rule_is_feasible_not_solved() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("problems/grasp-nonconvex.toml")
        .unwrap()
        .replace("restarts = 90", "restarts = 3")
        .replace("keep = 5", "keep = 3");
    let problem = dir.path().join("nonconvex.toml");
    std::fs::write(&problem, text).unwrap();
    let (_, v) = solve_json(&problem, &dir.path().join("out"));
    let designs = v["solutions"].as_array().unwrap();
    let plateau: Vec<&Value> = designs
        .iter()
        .filter(|d| d["termination"]["rule"] == "plateau")
        .collect();
    assert!(!plateau.is_empty(), "no run ended on a plateau: {v}");
    for d in &plateau {
        assert_eq!(d["termination"]["ipopt"], "User_Requested_Stop");
        assert!(
            matches!(d["status"].as_str(), Some("feasible" | "not_converged")),
            "{d}"
        );
    }
    assert!(plateau.iter().any(|d| d["status"] == "feasible"), "{v}");
    for d in designs {
        if d["status"] == "solved" {
            assert_eq!(d["termination"]["ipopt"], "Solve_Succeeded", "{d}");
        }
    }
}

/// The jawless-best case, as a file states it: design 1 without jaws (`complete: false`). No
/// command passes another design off as it: `export` (default `--rank 1`) refuses with the
/// reason and writes nothing, `--rank 2` exports design 2, `render` draws no `grasp-N.svg`
/// for a design that is not `solutions[N - 1]`, and `verify` names design 1 incomplete.
#[test]
fn a_jawless_best_design_is_never_replaced_by_another() {
    let dir = tempfile::tempdir().unwrap();
    let problem = small_problem(dir.path());
    let out = dir.path().join("out");
    let (_, mut v) = solve_json(&problem, &out);
    assert!(v["solutions"].as_array().unwrap().len() >= 2, "{v}");
    v["solutions"][0]["jaws"] = Value::Null;
    v["solutions"][0]["complete"] = Value::from(false);
    v["solutions"][0]["reason"] = Value::from("no jaw polygons: the jaw polygon is not simple");
    let tampered = out.join("jawless.json");
    std::fs::write(&tampered, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let e = effopt()
        .arg("export")
        .arg(&tampered)
        .args(["--format", "dxf", "--problem"])
        .arg(&problem)
        .output()
        .unwrap();
    assert_ne!(e.status.code(), Some(0), "{e:?}");
    let err = String::from_utf8_lossy(&e.stderr);
    assert!(
        err.contains("design 1 has no jaw polygons") && err.contains("not simple"),
        "{err}"
    );
    assert!(!out.join("jaw-0.dxf").exists());
    let e = effopt()
        .arg("export")
        .arg(&tampered)
        .args(["--format", "dxf", "--rank", "2", "--problem"])
        .arg(&problem)
        .output()
        .unwrap();
    assert!(matches!(e.status.code(), Some(0) | Some(3)), "{e:?}");
    assert!(out.join("jaw-0.dxf").exists() && out.join("jaw-1.dxf").exists());
    let figures = dir.path().join("figures");
    effopt()
        .arg("render")
        .arg(&problem)
        .arg(&tampered)
        .arg("--out")
        .arg(&figures)
        .output()
        .unwrap();
    assert!(!figures.join("grasp-1.svg").exists());
    assert!(!figures.join("grasp-2.svg").exists());
    let check = effopt()
        .arg("verify")
        .arg(&problem)
        .arg(&tampered)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&check.stdout);
    assert!(
        text.contains("gripper 1 (run") && text.contains("incomplete"),
        "{text}"
    );
    assert!(
        text.contains("no jaw polygons: the jaw polygon is not simple"),
        "{text}"
    );
}

/// A start rejected as not QP-feasible says whether any orientation could be feasible: both
/// jaws on the same frictionless face can never hold the object, whatever the orientation.
#[test]
fn an_impossible_grasp_says_no_orientation_can_be_feasible() {
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("same-face.toml");
    std::fs::write(
        &problem,
        "kind = \"grasp\"\nfriction = 0.0\nrestarts = 2\nkeep = 2\n[[objects]]\n\
         polygon = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n\
         contacts = [{ edge = 0, jaw = 0 }, { edge = 0, jaw = 1 }]\n",
    )
    .unwrap();
    let o = effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(dir.path().join("out"))
        .args(["--no-figures", "--jobs", "1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(
            "run 0 failed: no QP-feasible start: object 0: no orientation can be feasible"
        ),
        "{err}"
    );
    // The file says why there is no design, too.
    let text = std::fs::read_to_string(dir.path().join("out").join("solution.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["solutions"].as_array().map(Vec::len), Some(0), "{v}");
    let failed = v["failed"]
        .as_str()
        .unwrap_or_else(|| panic!("no reason: {v}"));
    assert!(
        failed.starts_with("run ") && failed.contains("no orientation can be feasible"),
        "{failed}"
    );
}
