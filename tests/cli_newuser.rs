//! What a new user met with problems of their own: `verify` and `render` of a solution in
//! millimetres (the tolerances are lengths, `tolerance * l`, not the relative tolerance), a
//! closed stdout (`effopt verify ... | head`), the message of an auto contact count out of
//! range, a JSON file with a trailing comma, the export report of a gripper, and figure labels
//! in metres.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn effopt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_effopt"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("effopt runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("effopt-newuser-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A hexagon of radius `1000 a` tipped over a vertex by a pusher (dofs x, theta) at the
/// pivot: in millimetres for `a = 1`, in metres for `a = 0.001`.
fn hexagon_tip(dir: &Path, name: &str, a: f64) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    let l = |v: f64| format!("{:?}", v * a);
    std::fs::write(
        &path,
        format!(
            r#"kind = "contact"
[effector]
dofs = ["x", "theta"]
start = [{p}, 0.0, 0.0]
max_speed = {speed}
max_turn_rate = 0.1
[object]
polygon = {{ regular = 6, radius = {r}, rotation = -1.0471975511965976, center = [0.0, {cy}] }}
[motion]
steps = 12
rotate = {{ pivot = [{p}, 0.0], angle = -1.0471975511965976 }}
[[contacts]]
edge = 3
t = 0.5
[[obstacles]]
polygon = [[{lo}, {lo2}], [{hi}, {lo2}], [{hi}, 0.0], [{lo}, 0.0]]
[[cost]]
term = "path_length"
"#,
            p = l(500.0),
            speed = l(100.0),
            r = l(1000.0),
            cy = l(866.0254037844386),
            lo = l(-5000.0),
            lo2 = l(-2000.0),
            hi = l(5000.0),
        ),
    )
    .unwrap();
    path
}

fn solve(problem: &Path, out: &Path) {
    let o = run(effopt()
        .args(["solve", "--quiet", "--no-figures", "--out"])
        .arg(out)
        .arg(problem));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
}

fn verify_json(problem: &Path, solution: &Path) -> (Option<i32>, serde_json::Value) {
    let o = run(effopt()
        .args(["verify", "--json"])
        .arg(problem)
        .arg(solution));
    let v = serde_json::from_slice(&o.stdout).expect("one JSON object");
    (o.status.code(), v)
}

/// `solution` with its `max_violation` set to `value` and every surface point moved by
/// `shift` along x, written to `to`.
fn edited(solution: &Path, to: &Path, value: f64, shift: f64) {
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(solution).unwrap()).unwrap();
    s["max_violation"] = value.into();
    for contact in s["surfaces"].as_array_mut().unwrap() {
        for p in contact.as_array_mut().unwrap() {
            p[0] = (p[0].as_f64().unwrap() + shift).into();
        }
    }
    std::fs::write(to, serde_json::to_string_pretty(&s).unwrap()).unwrap();
}

#[test]
fn a_millimetre_solution_is_compared_within_the_tolerance_times_its_length() {
    let dir = scratch("mm");
    let mm = hexagon_tip(&dir, "tip-mm", 1.0);
    let out = dir.join("out");
    solve(&mm, &out);
    let written = out.join("solution.json");
    let (code, v) = verify_json(&mm, &written);
    assert_eq!(code, Some(0), "{v}");
    let tol = v["tolerance"].as_f64().unwrap();
    // The object's radius is 1000: the tolerance is a length, 1e-8 x 1000.
    assert!((tol - 1e-5).abs() < 1e-12, "{tol}");
    let recomputed = v["max_violation"]["recomputed"].as_f64().unwrap();

    // Within the tolerance (but far above the relative 1e-8): verify and render accept it.
    let near = dir.join("near.json");
    edited(&written, &near, recomputed + 0.4 * tol, 0.4 * tol);
    let (code, v) = verify_json(&mm, &near);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["mismatches"].as_array().unwrap().len(), 0, "{v}");
    let o = run(effopt()
        .arg("render")
        .arg(&mm)
        .arg(&near)
        .arg("--out")
        .arg(dir.join("figs")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));

    // Beyond it: a mismatch, and render refuses.
    let far = dir.join("far.json");
    edited(&written, &far, recomputed + 3.0 * tol, 3.0 * tol);
    let (code, v) = verify_json(&mm, &far);
    assert_eq!(code, Some(3), "{v}");
    assert!(v["mismatches"][0]
        .as_str()
        .unwrap()
        .starts_with("max_violation"));
    let o = run(effopt()
        .arg("render")
        .arg(&mm)
        .arg(&far)
        .arg("--out")
        .arg(dir.join("figs2")));
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("surface points"));

    // The same problem in metres verifies too, with the design / 1000.
    let m = hexagon_tip(&dir, "tip-m", 0.001);
    let out_m = dir.join("out-m");
    solve(&m, &out_m);
    let (code, v) = verify_json(&m, &out_m.join("solution.json"));
    assert_eq!(code, Some(0), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stdout_is_an_error_message_and_status_1_not_a_panic() {
    let dir = scratch("pipe");
    let mm = hexagon_tip(&dir, "tip", 1.0);
    let out = dir.join("out");
    solve(&mm, &out);
    // A sibling test's fork that has not yet exec'd can hold the read end for a moment, and
    // then the write succeeds: such an attempt says nothing and is run again.
    let mut closed = false;
    for _attempt in 0..5 {
        let mut child = effopt()
            .arg("verify")
            .arg(&mm)
            .arg(out.join("solution.json"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader leaves before reading a byte.
        drop(child.stdout.take());
        let mut stderr = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        let status = child.wait().unwrap();
        assert!(!stderr.contains("panicked"), "{stderr}");
        if status.code() == Some(0) && stderr.is_empty() {
            continue;
        }
        assert_eq!(
            stderr.matches("error: cannot write to stdout").count(),
            1,
            "{stderr}"
        );
        assert_eq!(status.code(), Some(1), "{stderr}");
        closed = true;
        break;
    }
    assert!(closed, "no attempt met a closed stdout");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_auto_contact_count_out_of_range_reads_as_a_sentence() {
    let dir = scratch("auto");
    let path = dir.join("g.toml");
    std::fs::write(
        &path,
        "kind = \"grasp\"\n[[objects]]\npolygon = { regular = 3, radius = 1.0 }\ncontacts = { auto = [0, 1] }\n",
    )
    .unwrap();
    let o = run(effopt().arg("check").arg(&path));
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("objects[0].contacts.auto[0]: per-jaw contact count 0 is out of range; expected an integer per-jaw contact count from 1 to 4"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_trailing_comma_in_json_is_named_at_its_place() {
    let dir = scratch("comma");
    let path = dir.join("p.json");
    std::fs::write(
        &path,
        "{ \"kind\": \"contact\",\n  \"effector\": { \"dofs\": [\"x\", \"y\"] },\n  \"contacts\": [ { \"edge\": 3, \"t\": 0.5, } ]\n}\n",
    )
    .unwrap();
    let o = run(effopt().arg("check").arg(&path));
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("p.json:3:"), "{e}");
    assert!(e.contains("JSON allows no trailing comma"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A two-square gripper problem (sizes times `a`) in `dir`, solved into `dir/out`: the file.
fn two_square_gripper(dir: &Path, a: f64) -> PathBuf {
    let path = dir.join("g.toml");
    std::fs::write(
        &path,
        format!(
            "kind = \"grasp\"\nrestarts = 2\n[[objects]]\npolygon = {{ rectangle = [{s}, {s}] }}\ncontacts = [ {{ edge = 1, jaw = 0 }}, {{ edge = 3, jaw = 1 }} ]\n[[objects]]\npolygon = {{ rectangle = [{w}, {s}] }}\npose = [{x}, 0.0, 0.0]\ncontacts = [ {{ edge = 1, jaw = 0 }}, {{ edge = 3, jaw = 1 }} ]\n",
            s = a,
            w = 2.0 * a,
            x = 3.0 * a
        ),
    )
    .unwrap();
    let o = run(effopt()
        .args(["solve", "--quiet", "--no-figures", "--jobs", "1", "--out"])
        .arg(dir.join("out"))
        .arg(&path));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    path
}

#[test]
fn a_gripper_export_report_names_objects_not_steps() {
    let dir = scratch("jaws");
    two_square_gripper(&dir, 1.0);
    let out = dir.join("out");
    let o = run(effopt()
        .arg("export")
        .arg(out.join("solution.json"))
        .args(["--format", "svg", "--out"])
        .arg(dir.join("jaws")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report = text(&o.stdout) + &text(&o.stderr);
    assert!(report.contains("jaw-0.svg: profile:"), "{report}");
    assert!(report.contains(" at object "), "{report}");
    assert!(!report.contains(" step "), "{report}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The `<text>` tags of `svg`: (font-size, the scale of their transform).
fn labels(svg: &str) -> Vec<(String, f64)> {
    svg.split("<text")
        .skip(1)
        .map(|part| {
            let tag = part.split_once('>').unwrap().0;
            let value = |name: &str| {
                let start = tag.find(&format!(" {name}=\"")).unwrap() + name.len() + 3;
                tag[start..].split('"').next().unwrap().to_owned()
            };
            let transform = value("transform");
            let scale = transform
                .split("scale(")
                .nth(1)
                .and_then(|r| r.split(')').next())
                .and_then(|v| v.parse().ok())
                .expect("a scale");
            (value("font-size"), scale)
        })
        .collect()
}

#[test]
fn figure_labels_are_the_same_in_metres_and_in_millimetres() {
    let dir = scratch("labels");
    let mut figures = Vec::new();
    for (name, a) in [("tip-mm", 1.0), ("tip-m", 0.001)] {
        let problem = hexagon_tip(&dir, name, a);
        let svg = dir.join(format!("{name}.svg"));
        let o = run(effopt()
            .arg("check")
            .arg(&problem)
            .arg("--figure")
            .arg(&svg));
        assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
        figures.push(labels(&std::fs::read_to_string(&svg).unwrap()));
    }
    let (mm, m) = (&figures[0], &figures[1]);
    assert!(!mm.is_empty());
    assert_eq!(mm.len(), m.len());
    for ((size_mm, scale_mm), (size_m, scale_m)) in mm.iter().zip(m) {
        // Written at one font size, sized by the transform: 1000 times smaller in metres.
        assert_eq!(size_mm, "10");
        assert_eq!(size_m, "10");
        assert!(
            (scale_mm / scale_m / 1000.0 - 1.0).abs() < 1e-5,
            "{scale_mm} vs {scale_m}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `effopt check` of `body` (TOML) in a scratch folder: its exit status, stdout and stderr.
fn check_toml(name: &str, body: &str) -> (Option<i32>, String) {
    let dir = scratch(name);
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, body).unwrap();
    let o = run(effopt().arg("check").arg(&path));
    let _ = std::fs::remove_dir_all(&dir);
    // The summary line goes to stdout, errors to stderr.
    (o.status.code(), text(&o.stdout) + &text(&o.stderr))
}

const L_SHAPE_SLIDE: &str = r#"kind = "contact"
[effector]
dofs = ["x", "y"]
[object]
polygon = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]
[motion]
steps = 4
keyframes = [ { step = 0, pose = [0.0, 0.0, 0.0] }, { step = 4, pose = [1.0, 0.0, 0.0] } ]
[[contacts]]
vertex = 2
"#;

#[test]
fn a_repeated_path_length_contact_or_dof_is_named_not_a_garbled_limit() {
    // With N_c = 1, `contacts = [0, 0]` used to read "2 contact indices, more than the limit of
    // 1; expected at most 1 contact indices (Limits::(N_c))"; four DOFs read likewise.
    let cost = format!("{L_SHAPE_SLIDE}[[cost]]\nterm = \"path_length\"\ncontacts = [0, 0]\n");
    let (code, e) = check_toml("twice", &cost);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains(":13:16: cost[0].contacts[1]: contact 0 is listed twice"),
        "{e}"
    );
    assert!(!e.contains("Limits::"), "{e}");
    let out_of_range = cost.replace("[0, 0]", "[1]");
    let (code, e) = check_toml("range", &out_of_range);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("cost[0].contacts[0]: contact index 1 is out of range; expected an integer contact index from 0 to 0"),
        "{e}"
    );
    let dofs = L_SHAPE_SLIDE.replace(r#"["x", "y"]"#, r#"["x", "y", "theta", "y"]"#);
    let (code, e) = check_toml("dofs", &dofs);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("effector.dofs[3]: the DOF `y` is listed twice"),
        "{e}"
    );
    assert!(!e.contains("Limits::"), "{e}");
}

#[test]
fn a_stray_incomplete_step_in_a_shorthand_file_is_reported_as_the_mix() {
    // A `[[steps]]` without contacts in a shorthand file used to be refused as
    // "steps[0].contacts: the required field `contacts` is missing", which sends the user to
    // complete a step they never meant to write.
    let mixed = format!("{L_SHAPE_SLIDE}[[steps]]\npose = [0.0, 0.0, 0.0]\n");
    let (code, e) = check_toml("mixed", &mixed);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains(":4:1: object: the file has both `[[steps]]` and the motion shorthand (`object`, `motion`, `contacts`)"),
        "{e}"
    );
    // The same in JSON, where the location comes from the text scanner.
    let dir = scratch("mixed-json");
    let path = dir.join("m.json");
    std::fs::write(
        &path,
        r#"{"kind": "contact", "effector": {"dofs": ["x"]},
 "motion": {"steps": 2, "rotate": {"pivot": [0, 0], "angle": 1}},
 "steps": [{"pose": [0, 0, 0]}]}"#,
    )
    .unwrap();
    let o = run(effopt().arg("check").arg(&path));
    let e = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains("m.json:2:12: motion: the file has both `[[steps]]` and the motion shorthand (`motion`)"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // A shorthand file without `[[steps]]` whose structure fails is still told its own fault.
    let (code, e) = check_toml("plain", &L_SHAPE_SLIDE.replace("steps = 4\n", ""));
    assert_eq!(code, Some(2), "{e}");
    assert!(!e.contains("both `[[steps]]`"), "{e}");
    // A file with only `[[steps]]` keeps the message about its incomplete step.
    let canonical =
        "kind = \"contact\"\n[effector]\ndofs = [\"x\"]\n[[steps]]\npose = [0.0, 0.0, 0.0]\n";
    let (code, e) = check_toml("canonical", canonical);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("steps[0].contacts: the required field `contacts` is missing"),
        "{e}"
    );
}

#[test]
fn an_unusable_contact_summary_names_the_violated_families_as_verify_does() {
    // Vertex 2 of the L moves through a fixed block: no effector can keep the obstacle
    // constraint (2.3d), so the solve ends unusable, and `max_violation` alone did not say
    // which constraint to look at.
    let dir = scratch("violated");
    let path = dir.join("v.toml");
    std::fs::write(
        &path,
        format!(
            "{L_SHAPE_SLIDE}[[obstacles]]\npolygon = [[1.5, 0.5], [3.5, 0.5], [3.5, 1.5], [1.5, 1.5]]\n[solver]\nmax_iterations = 20\n"
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let o = run(effopt()
        .args(["solve", "--no-figures", "--json", "--out"])
        .arg(&out)
        .arg(&path));
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let detail = summary["problems"][0]["detail"]
        .as_str()
        .unwrap()
        .to_owned();
    let (code, v) = verify_json(&path, &out.join("solution.json"));
    assert_eq!(code, Some(3));
    let tol = v["tolerance"].as_f64().unwrap();
    let (_, listed) = detail.split_once("; violated: ").expect(&detail);
    // "name value, name value, ..." worst first.
    let shown: Vec<(String, f64)> = listed
        .split(", ")
        .map(|item| {
            let (name, x) = item.rsplit_once(' ').expect(item);
            (name.to_owned(), x.parse().expect(item))
        })
        .collect();
    assert_eq!(shown[0].0, "obstacles (2.3d)", "{detail}");
    assert!(shown.windows(2).all(|w| w[0].1 >= w[1].1), "{detail}");
    for (name, family) in v["families"].as_object().unwrap() {
        let x = family["violation"].as_f64().unwrap();
        match shown.iter().find(|(n, _)| n == name) {
            Some((_, y)) => assert!(
                x > tol && (x - y).abs() <= 0.005 * x,
                "{name} {x}: {detail}"
            ),
            None => assert!(x <= tol, "{name} {x} not named: {detail}"),
        }
    }
    // A usable point names none.
    let usable = dir.join("ok.toml");
    std::fs::write(&usable, L_SHAPE_SLIDE).unwrap();
    let o = run(effopt()
        .args(["solve", "--no-figures", "--json", "--out"])
        .arg(dir.join("ok"))
        .arg(&usable));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(!text(&o.stdout).contains("violated:"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn keep_above_restarts_names_both_values() {
    // It read "number of kept solutions (at most `restarts`) 8 is out of range; expected an
    // integer number of kept solutions (at most `restarts`) from 1 to 5".
    let grasp = "kind = \"grasp\"\nrestarts = 5\nkeep = 8\n[[objects]]\npolygon = { rectangle = [1.0, 1.0] }\ncontacts = [ { edge = 1, jaw = 0 }, { edge = 3, jaw = 1 } ]\n";
    let (code, e) = check_toml("keep", grasp);
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains(":3:8: keep: keep = 8 is more than restarts = 5: a run keeps at most one design; expected keep at most `restarts`, from 1 to 5, or more restarts"),
        "{e}"
    );
    let (code, e) = check_toml("keep0", &grasp.replace("keep = 8", "keep = 0"));
    assert_eq!(code, Some(2), "{e}");
    assert!(
        e.contains("keep: number of kept designs 0 is out of range; expected an integer number of kept designs from 1 to 5"),
        "{e}"
    );
    let (code, e) = check_toml("keep5", &grasp.replace("keep = 8", "keep = 5"));
    assert_eq!(code, Some(0), "{e}");
}

#[test]
fn check_warns_of_a_contact_that_the_motion_puts_inside_an_obstacle() {
    // A wheel rolled half a turn carries vertex 4 (radius 1) to 1 - 0.98 = 0.02 below the
    // floor: no effector can keep Eq. (2.3d), and `solve` spent 3000 iterations to end
    // `not_converged`. `check` says so at once.
    let wheel = |end: f64| {
        format!(
            r#"kind = "contact"
[effector]
dofs = ["x", "y", "theta"]
[object]
polygon = {{ regular = 16, radius = 1.0 }}
[motion]
steps = 8
interpolation = "linear"
keyframes = [ {{ step = 0, pose = [0.0, 0.98, 0.0] }}, {{ step = 8, pose = [{x}, 0.98, {end}] }} ]
[[contacts]]
vertex = 4
[[obstacles]]
polygon = [[-10.0, -1.0], [10.0, -1.0], [10.0, 0.0], [-10.0, 0.0]]
"#,
            x = -end
        )
    };
    let (code, e) = check_toml("wheel", &wheel(std::f64::consts::PI));
    assert_eq!(code, Some(0), "{e}");
    assert!(
        e.contains("warning: contact 0 at step 8 lies 2.000e-2 inside obstacle 0 (world frame)"),
        "{e}"
    );
    let dir = scratch("wheel-json");
    let path = dir.join("w.toml");
    std::fs::write(&path, wheel(std::f64::consts::PI)).unwrap();
    let o = run(effopt().args(["check", "--json"]).arg(&path));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["contact_in_obstacle"];
    assert_eq!(
        (c["contact"].as_u64(), c["step"].as_u64()),
        (Some(0), Some(8))
    );
    assert_eq!(c["obstacle"].as_u64(), Some(0));
    assert!((c["depth"].as_f64().unwrap() - 0.02).abs() < 1e-9, "{v}");
    // Rolled 2.8 rad, the vertex stays above the floor: no warning, and `null` in JSON.
    std::fs::write(&path, wheel(2.8)).unwrap();
    let o = run(effopt().args(["check", "--json"]).arg(&path));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["contact_in_obstacle"].is_null(), "{v}");
    let (code, e) = check_toml("wheel-ok", &wheel(2.8));
    assert_eq!(code, Some(0), "{e}");
    assert!(!e.contains("warning"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `verify --json` writes a gripper design's `max_violation` as the contact form does, in the
/// file's length unit next to the written value (a new user found the internal value under
/// that key, 30x off from solution.json's in a millimetre file).
#[test]
fn a_gripper_max_violation_is_verified_in_the_files_units() {
    let dir = scratch("grasp-mm");
    let path = two_square_gripper(&dir, 10.0);
    let out = dir.join("out");
    let solution = out.join("solution.json");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&solution).unwrap()).unwrap();
    let (code, v) = verify_json(&path, &solution);
    assert_eq!(code, Some(0), "{v}");
    for (design, w) in v["designs"]
        .as_array()
        .unwrap()
        .iter()
        .zip(written["solutions"].as_array().unwrap())
    {
        let m = &design["max_violation"];
        assert_eq!(m["written"], w["max_violation"], "{v}");
        let recomputed = m["recomputed"].as_f64().unwrap();
        let file = w["max_violation"].as_f64().unwrap();
        let unit = design["length_unit"].as_f64().unwrap();
        assert!(unit > 1.0, "{v}");
        // Same unit: equal within the tolerance times the length, not a factor `unit` apart.
        assert!((recomputed - file).abs() <= 1e-6 * unit, "{v}");
        assert!(design["largest_violation"].is_number(), "{v}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
