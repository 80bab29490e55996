//! What a new user hit: robustness of a design with automatic contacts, the exit status of a
//! grasp multi-start stopped by `--time-limit`, `--json` with `--verbose`, the grasp `--json`
//! summary alone on stdout, grasp-only flags refused on contact problems, the Hessian label
//! under `--ipopt-options`, `render` of another problem's solution, the message of a
//! float where a whole number is expected (and of a list entry, a list, a boolean), `export
//! --out` as a file or a folder, `robustness` of a design that misses its constraints, the
//! label of an unnamed grasp problem, the figures of an unusable point that leaves no
//! effector profile, and `check` on contacts whose friction cones cannot balance.

use std::path::Path;
use std::process::{Command, Output};

fn effopt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_effopt"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("effopt runs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A unit square whose contacts the program chooses, `restarts` runs.
fn auto_square(dir: &Path, restarts: usize) -> std::path::PathBuf {
    let path = dir.join(format!("square-{restarts}.toml"));
    std::fs::write(
        &path,
        format!(
            "kind = \"grasp\"\nrestarts = {restarts}\n[[objects]]\npolygon = {{ rectangle = [1.0, 1.0] }}\ncontacts = \"auto\"\n"
        ),
    )
    .unwrap();
    path
}

/// The triangle of `name`, turned a quarter turn about its centroid and held at the middles
/// of its two upper sides; `apex` is its top vertex.
fn triangle(dir: &Path, name: &str, apex: f64) -> std::path::PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            r#"kind = "contact"
name = "{name}"
[effector]
dofs = ["x", "y", "theta"]
max_speed = 0.2
max_turn_rate = 0.2
[object]
polygon = [[0.0, 0.0], [2.0, 0.0], [1.0, {apex}]]
[motion]
steps = 8
rotate = {{ pivot = [1.0, 0.5], angle = 1.0 }}
[[contacts]]
edge = 1
t = 0.5
[[contacts]]
edge = 2
t = 0.5
[[cost]]
term = "path_length"
"#
        ),
    )
    .unwrap();
    path
}

fn solve_quiet(problem: &Path, out: &Path, extra: &[&str]) -> Output {
    run(effopt()
        .arg("solve")
        .arg(problem)
        .args(["--no-figures", "--quiet", "--out"])
        .arg(out)
        .args(extra))
}

#[test]
fn robustness_reads_the_contacts_an_auto_design_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let problem = auto_square(dir.path(), 2);
    let out = dir.path().join("g");
    let o = solve_quiet(&problem, &out, &["--jobs", "1"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = run(effopt()
        .arg("robustness")
        .arg(&problem)
        .arg(out.join("solution.json"))
        .args(["--samples", "20", "--jobs", "1", "--out"])
        .arg(dir.path().join("rob")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("rob/robustness.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(report["samples"], 20, "{report}");
    // One object: the figure is one column wide, and the title must still fit.
    texts_fit(&std::fs::read_to_string(dir.path().join("rob/robustness.svg")).unwrap());
}

/// The value of attribute `name` in the tag `tag` (`<svg ...>`, `<text ...>`).
fn attr(tag: &str, name: &str) -> Option<f64> {
    let start = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    tag[start..].split('"').next()?.parse().ok()
}

/// Every `<text>` of `svg` lies inside its picture: its baseline above the bottom edge and its
/// estimated width (0.55 em a character, sans-serif) left of the right edge.
fn texts_fit(svg: &str) {
    let root = &svg[..svg.find('>').unwrap()];
    let (w, h) = (attr(root, "width").unwrap(), attr(root, "height").unwrap());
    let mut count = 0;
    for part in svg.split("<text").skip(1) {
        let (tag, rest) = part.split_once('>').unwrap();
        let content = rest.split("</text>").next().unwrap();
        let (x, y) = (attr(tag, "x").unwrap(), attr(tag, "y").unwrap());
        let size = attr(tag, "font-size").unwrap_or(11.0);
        let right = x + 0.55 * size * content.chars().count() as f64;
        assert!(
            y <= h,
            "{content:?} at y = {y} below the picture ({h} high)"
        );
        assert!(
            right <= w,
            "{content:?} reaches x = {right}, the picture is {w} wide"
        );
        count += 1;
    }
    assert!(count > 0, "no text in the figure");
}

#[test]
fn a_grasp_multistart_stopped_by_the_time_limit_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let problem = auto_square(dir.path(), 40);
    let out = dir.path().join("g");
    let o = solve_quiet(&problem, &out, &["--jobs", "1", "--time-limit", "0.2"]);
    let solution: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    assert_eq!(solution["stopped"], "time_limit", "{solution}");
    assert!(solution["runs"].as_u64().unwrap() < 40, "{solution}");
    // The best design of the runs done is usable, but the runs asked for were not done.
    let best = solution["solutions"][0]["status"].as_str().unwrap();
    assert!(best == "solved" || best == "feasible", "{solution}");
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
}

#[test]
fn json_with_verbose_keeps_stdout_one_object_and_ipopt_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .args(["--no-figures", "--json", "--verbose", "--out"])
        .arg(dir.path().join("o")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert_eq!(out.trim().lines().count(), 1, "{out}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["problems"][0]["status"], "solved", "{v}");
    assert!(text(&o.stderr).contains("iter"), "{}", text(&o.stderr));
}

#[test]
fn grasp_json_prints_no_human_summary_on_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let problem = auto_square(dir.path(), 2);
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .args(["--no-figures", "--json", "--jobs", "1", "--out"])
        .arg(dir.path().join("g")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(!err.contains("runs done"), "{err}");
    assert!(!err.contains("wrote"), "{err}");
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    assert_eq!(v["problems"][0]["kind"], "grasp", "{v}");
}

#[test]
fn grasp_only_flags_of_robustness_and_export_are_refused_on_contact_problems() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let out = dir.path().join("o");
    let o = solve_quiet(&problem, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    for flag in [
        &["--rank", "2"][..],
        &["--opening", "0.5"],
        &["--jaw-shape", "0.3"],
    ] {
        let o = run(effopt()
            .arg("robustness")
            .arg(&problem)
            .arg(out.join("solution.json"))
            .args(["--samples", "4", "--jobs", "1", "--out"])
            .arg(dir.path().join("rob"))
            .args(flag));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flag:?}: {err}");
        assert!(
            err.contains(flag[0]) && err.contains("grasp problems only"),
            "{err}"
        );
        assert!(!dir.path().join("rob").exists());
    }
    let o = run(effopt()
        .arg("export")
        .arg(out.join("solution.json"))
        .args(["--format", "stl", "--rank", "2"]));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--rank"), "{err}");
    assert!(!out.join("profile.stl").exists());
}

#[test]
fn the_hessian_label_says_limited_memory_when_the_option_file_asks_for_it() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let opt = dir.path().join("lbfgs.opt");
    std::fs::write(&opt, "hessian_approximation limited-memory\n").unwrap();
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .args(["--no-figures", "--json", "--ipopt-options"])
        .arg(&opt)
        .arg("--out")
        .arg(dir.path().join("o")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    let detail = v["problems"][0]["detail"].as_str().unwrap();
    assert!(detail.contains("limited-memory hessian"), "{detail}");
}

#[test]
fn render_refuses_a_solution_of_another_object_but_not_of_a_renamed_problem() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let out = dir.path().join("o");
    let o = solve_quiet(&problem, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let solution = out.join("solution.json");
    // The same counts, another object: the rigid turn still fits, its surfaces do not.
    let other = triangle(dir.path(), "taller", 1.6);
    let o = run(effopt()
        .arg("render")
        .arg(&other)
        .arg(&solution)
        .arg("--out")
        .arg(dir.path().join("r1")));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("does not look like a solution of"), "{err}");
    assert!(!dir.path().join("r1/world.svg").exists());
    // Only the name differs: drawn.
    let renamed = triangle(dir.path(), "renamed", 1.5);
    let o = run(effopt()
        .arg("render")
        .arg(&renamed)
        .arg(&solution)
        .arg("--out")
        .arg(dir.path().join("r2")));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(dir.path().join("r2/world.svg").exists());
}

#[test]
fn a_float_edge_is_asked_for_as_a_whole_number_with_its_place() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(triangle(dir.path(), "tri", 1.5)).unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, good.replacen("edge = 1\n", "edge = 3.0\n", 1)).unwrap();
    let o = run(effopt().arg("check").arg(&bad));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.toml:13:8: contacts[0].edge"), "{err}");
    assert!(err.contains("edge must be a whole number"), "{err}");
    assert!(err.contains("e.g. `edge = 3`"), "{err}");
    assert!(!err.contains("i64"), "{err}");
}

#[test]
fn export_out_is_a_file_with_the_formats_extension_and_otherwise_a_folder() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let out = dir.path().join("o");
    let o = solve_quiet(&problem, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let export = |format: &str, to: &Path| {
        run(effopt()
            .arg("export")
            .arg(out.join("solution.json"))
            .args(["--format", format, "--out"])
            .arg(to))
    };
    // A folder that does not exist yet, one that does, and a file name.
    let fresh = dir.path().join("profiles");
    let o = export("stl", &fresh);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(fresh.join("profile.stl").is_file());
    let o = export("dxf", &fresh);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(fresh.join("profile.dxf").is_file() && fresh.join("profile.stl").is_file());
    let file = dir.path().join("cut.SVG");
    let o = export("svg", &file);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(file.is_file());
    assert!(
        text(&o.stdout).contains("cut.SVG: profile"),
        "{}",
        text(&o.stdout)
    );
    // A name with another extension is a folder: an STL is never written under `.dxf`.
    let other = dir.path().join("part.dxf");
    let o = export("stl", &other);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(other.join("profile.stl").is_file());
}

#[test]
fn robustness_refuses_a_design_that_misses_its_constraints_unless_forced() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let out = dir.path().join("o");
    let o = solve_quiet(&problem, &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // The same design, as a solve that ended short of the constraints would write it.
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    s["status"] = "not_converged".into();
    let unusable = dir.path().join("not-converged.json");
    std::fs::write(&unusable, s.to_string()).unwrap();
    let measure = |rob: &Path, extra: &[&str]| {
        run(effopt()
            .arg("robustness")
            .arg(&problem)
            .arg(&unusable)
            .args(["--samples", "4", "--jobs", "1", "--out"])
            .arg(rob)
            .args(extra))
    };
    let refused = dir.path().join("refused");
    let o = measure(&refused, &[]);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("`not_converged`") && err.contains("--force"),
        "{err}"
    );
    assert!(!refused.exists());
    let forced = dir.path().join("forced");
    let o = measure(&forced, &["--force"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(forced.join("robustness.json").is_file() && forced.join("robustness.svg").is_file());
    // The contact report's title and legend lie inside the picture.
    texts_fit(&std::fs::read_to_string(forced.join("robustness.svg")).unwrap());
}

#[test]
fn list_entries_lists_and_booleans_are_asked_for_as_they_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(triangle(dir.path(), "tri", 1.5)).unwrap();
    let check = |name: &str, body: String| {
        let bad = dir.path().join(name);
        std::fs::write(&bad, body).unwrap();
        let o = run(effopt().arg("check").arg(&bad));
        assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
        text(&o.stderr)
    };
    let cost = "term = \"path_length\"\n";
    // A float inside a list of indices: the example keeps the brackets.
    let err = check(
        "entry.toml",
        good.replacen(cost, "term = \"path_length\"\ncontacts = [1.0]\n", 1),
    );
    assert!(err.contains("cost[0].contacts[0]"), "{err}");
    assert!(
        err.contains("each entry of contacts must be a whole number"),
        "{err}"
    );
    assert!(err.contains("e.g. `contacts = [0, 3]`"), "{err}");
    // A bare number where a list is expected.
    let err = check(
        "list.toml",
        good.replacen(cost, "term = \"path_length\"\ncontacts = 1\n", 1),
    );
    assert!(err.contains("cost[0].contacts"), "{err}");
    assert!(err.contains("a list in square brackets"), "{err}");
    assert!(!err.contains("a sequence"), "{err}");
    // A quoted truth value.
    let err = check(
        "bool.toml",
        good.replacen("[effector]\n", "[effector]\nfix_start = \"yes\"\n", 1),
    );
    assert!(err.contains("effector.fix_start"), "{err}");
    assert!(err.contains("`true` or `false`"), "{err}");
    assert!(!err.contains("a boolean"), "{err}");
}

#[test]
fn an_unnamed_grasp_problem_is_labelled_by_the_path_given() {
    let dir = tempfile::tempdir().unwrap();
    let problem = auto_square(dir.path(), 2);
    let out = dir.path().join("o");
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .args(["--no-figures", "--jobs", "1", "--out"])
        .arg(&out));
    let err = text(&o.stderr);
    assert!(
        err.starts_with(&format!("{}: 2 of 2 runs done", problem.display())),
        "{err}"
    );
    assert!(!err.contains("problem.toml:"), "{err}");
}

/// Pickup 1 started with the disk sunk into the ground (its first keyframe at y = 0) and Ipopt
/// allowed no iteration: a `not_converged` point whose snapshots cover every backing band.
#[test]
fn an_unusable_point_without_a_profile_keeps_its_exit_status_and_gets_its_other_figures() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text_in = std::fs::read_to_string(root.join("problems/pickup-1.toml")).unwrap();
    let sunk = text_in.replace(
        "pose = [0.0, 0.9914448613738104, 0.0]",
        "pose = [0.0, 0.0, 0.0]",
    );
    assert_ne!(sunk, text_in, "the keyframe to change is in pickup-1.toml");
    let problem = dir.path().join("sunk.toml");
    std::fs::write(&problem, sunk).unwrap();
    let options = dir.path().join("ipopt.opt");
    std::fs::write(&options, "max_iter 0\n").unwrap();
    let out = dir.path().join("out");
    let o = run(effopt()
        .args(["solve".as_ref(), problem.as_os_str(), "--out".as_ref()])
        .arg(&out)
        .arg("--ipopt-options")
        .arg(&options));
    // The status's exit 3, not the "error outside the problem" of a figure that failed.
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let stderr = text(&o.stderr);
    assert!(
        stderr.contains("no effector profile for a not_converged point"),
        "{stderr}"
    );
    assert!(!stderr.contains("error:"), "{stderr}");
    for f in ["solution.json", "world.svg", "effector.svg", "motion.svg"] {
        assert!(out.join(f).is_file(), "{f} is written");
    }
    // `render` of that solution draws the same figures and says the same.
    let again = dir.path().join("again");
    let o = run(effopt()
        .args(["render".as_ref(), problem.as_os_str()])
        .arg(out.join("solution.json"))
        .arg("--out")
        .arg(&again));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(text(&o.stderr).contains("note: no effector profile"));
    assert!(again.join("effector.svg").is_file());
}

/// Both jaws on the square's bottom face: `check` says what `solve` finds at once, that the
/// forces cannot balance at any orientation; a square held on opposite faces gets no warning.
#[test]
fn check_warns_of_contacts_whose_friction_cones_cannot_balance() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, contacts: &str| {
        let path = dir.path().join(name);
        std::fs::write(
            &path,
            format!(
                "kind = \"grasp\"\nrestarts = 2\n[[objects]]\npolygon = {{ rectangle = [1.0, 1.0] }}\ncontacts = [{contacts}]\n"
            ),
        )
        .unwrap();
        path
    };
    let same = write("same.toml", "{ edge = 0, jaw = 0 }, { edge = 0, jaw = 1 }");
    let o = run(effopt().arg("check").arg(&same));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout) + &text(&o.stderr);
    assert!(
        out.contains("warning: object 0: no orientation can be feasible")
            && out.contains("1.5708 rad"),
        "{out}"
    );
    let o = run(effopt().args(["check", "--json"]).arg(&same));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["no_stable_grasp"][0]["object"], 0, "{v}");
    assert!(v["no_stable_grasp"][0]["reason"]
        .as_str()
        .unwrap()
        .contains("cannot balance"));
    let opposite = write(
        "opposite.toml",
        "{ edge = 3, jaw = 0 }, { edge = 1, jaw = 1 }",
    );
    let o = run(effopt().args(["check", "--json"]).arg(&opposite));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["no_stable_grasp"], serde_json::json!([]), "{v}");
    let o = run(effopt().arg("check").arg(&opposite));
    assert!(!(text(&o.stdout) + &text(&o.stderr)).contains("warning"));
}

/// A four-point star held against gravity by two inner edges per jaw, and a square: the one
/// run's design (`solved`) has jaws that pass through each other while closing on the star.
const STAR_GRIPPER: &str = r#"kind = "grasp"
friction = 0.5
preload = 2.0
wrench = [0.0, -0.5, 0.0]
cost = "none"
restarts = 1
keep = 1
seed = 5
[[objects]]
polygon = [[1.0, 0.0], [0.3, 0.3], [0.0, 1.0], [-0.3, 0.3], [-1.0, 0.0], [-0.3, -0.3], [0.0, -1.0], [0.3, -0.3]]
contacts = [ { edge = 0, jaw = 1 }, { edge = 7, jaw = 1 }, { edge = 3, jaw = 0 }, { edge = 4, jaw = 0 } ]
[[objects]]
polygon = { rectangle = [1.2, 1.2] }
pose = [4.0, 0.0, 0.0]
contacts = [ { edge = 1, jaw = 1 }, { edge = 3, jaw = 0 } ]
"#;

/// A usable design whose jaws interpenetrate (`effopt verify`'s family, reported but not
/// counted in the status) is named in the solve summary, on stderr and in `--json`'s `notes`,
/// with the overlap verify finds, in the file's length unit; a design without it has no such
/// note.
#[test]
fn a_usable_design_with_interpenetrating_jaws_is_named_in_the_summary() {
    let dir = std::env::temp_dir().join(format!("effopt-trial-inter-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("star.toml");
    std::fs::write(&path, STAR_GRIPPER).unwrap();
    let out = dir.join("out");
    let o = run(effopt()
        .args(["solve", "--jobs", "1", "--no-figures", "--out"])
        .arg(&out)
        .arg(&path));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let v = run(effopt()
        .args(["verify", "--json"])
        .arg(&path)
        .arg(out.join("solution.json")));
    let v: serde_json::Value = serde_json::from_slice(&v.stdout).unwrap();
    let design = &v["designs"][0];
    let family = &design["families"]["jaw interpenetration"];
    assert_eq!(family["passed"], false, "{v}");
    assert_eq!(family["counted"], false, "{v}");
    assert_eq!(design["passed"], true, "{v}");
    let overlap = family["violation"].as_f64().unwrap() * design["length_unit"].as_f64().unwrap();
    let line = err
        .lines()
        .find(|l| l.contains("jaws interpenetrate"))
        .unwrap_or_else(|| panic!("no interpenetration note: {err}"));
    let status = design["status"].as_str().unwrap();
    assert!(
        line.contains(&format!("design 1 (run 0, {status})")),
        "{line}"
    );
    assert!(
        line.contains(&format!("by {overlap:.3e} closing on object 0")),
        "{line}"
    );
    assert!(line.contains("--jaw-keepout"), "{line}");

    let o = run(effopt()
        .args(["solve", "--jobs", "1", "--no-figures", "--json", "--out"])
        .arg(dir.join("json"))
        .arg(&path));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let notes = s["problems"][0]["notes"].as_array().unwrap();
    assert_eq!(notes.len(), 1, "{s}");
    assert!(line.ends_with(notes[0].as_str().unwrap()), "{line} / {s}");

    // `effopt export` of that design says it too (its jaw checks do not cover it).
    let o = run(effopt()
        .args(["export", "--format", "svg", "--out"])
        .arg(dir.join("export"))
        .arg(out.join("solution.json")));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let exported = err
        .lines()
        .find(|l| l.contains("jaws interpenetrate"))
        .unwrap_or_else(|| panic!("no interpenetration note from export: {err}"));
    assert!(exported.ends_with(notes[0].as_str().unwrap()), "{exported}");

    // The square alone: its jaws stay apart, no note.
    let square = dir.join("square.toml");
    let body = "kind = \"grasp\"\nrestarts = 1\n[[objects]]\npolygon = { rectangle = [1.2, 1.2] }\ncontacts = [ { edge = 1, jaw = 1 }, { edge = 3, jaw = 0 } ]\n";
    std::fs::write(&square, body).unwrap();
    let o = run(effopt()
        .args(["solve", "--jobs", "1", "--no-figures", "--json", "--out"])
        .arg(dir.join("square"))
        .arg(&square));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        s["problems"][0]["status"]
            .as_str()
            .map(|w| w == "solved" || w == "feasible"),
        Some(true),
        "{s}"
    );
    assert_eq!(s["problems"][0]["notes"], serde_json::json!([]), "{s}");
    let o = run(effopt()
        .args(["export", "--format", "svg", "--out"])
        .arg(dir.join("square-export"))
        .arg(dir.join("square").join("solution.json")));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(!err.contains("interpenetrate"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A number written as text (`angle = "0.5"`) or as a truth value is asked for as a number,
/// with an example, not with Rust's type name `f64`; in a list the entries are.
#[test]
fn a_quoted_number_is_asked_for_as_a_number_not_as_f64() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(triangle(dir.path(), "tri", 1.5)).unwrap();
    let cases = [
        (
            "bad.toml",
            good.replacen("angle = 1.0", "angle = \"1.0\"", 1),
            "motion.rotate.angle: angle must be a number, not string \"1.0\"",
            "e.g. `angle = 0.5`",
        ),
        (
            "list.toml",
            good.replacen("max_speed = 0.2", "max_speed = true", 1),
            "effector.max_speed: max_speed must be a number, not boolean `true`",
            "a number (no quotes)",
        ),
        (
            "pivot.toml",
            good.replacen("pivot = [1.0, 0.5]", "pivot = [1.0, \"0.5\"]", 1),
            "each entry of pivot must be a number",
            "a list of numbers",
        ),
    ];
    for (name, body, problem, expected) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, body).unwrap();
        let o = run(effopt().arg("check").arg(&path));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains(problem), "{err}");
        assert!(err.contains(expected), "{err}");
        assert!(!err.contains("f64"), "{err}");
    }
    let json = dir.path().join("q.json");
    std::fs::write(
        &json,
        r#"{"kind": "grasp-quality", "friction": "0.3", "objects": []}"#,
    )
    .unwrap();
    let o = run(effopt().arg("check").arg(&json));
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("friction must be a number"), "{err}");
    assert!(err.contains("e.g. `\"friction\": 0.5`"), "{err}");
}

/// `--linear-solver ldl` where the LDLᵀ library cannot be loaded (a binary copied elsewhere;
/// here `EFFOPT_LIBHSL` names a missing file) solves with MUMPS, says so on stderr without
/// `--verbose`, with where the library is looked for, and writes `mumps`; `--json` keeps
/// stderr free of it.
#[test]
fn an_ldl_request_that_falls_back_to_mumps_is_said_without_verbose() {
    let dir = tempfile::tempdir().unwrap();
    let problem = triangle(dir.path(), "tri", 1.5);
    let missing = dir.path().join("nowhere").join("libhsl.so");
    let solve = |out: &str, json: bool| {
        let mut cmd = effopt();
        cmd.env("EFFOPT_LIBHSL", &missing)
            .args(["solve", "--linear-solver", "ldl", "--no-figures", "--out"])
            .arg(dir.path().join(out))
            .arg(&problem);
        if json {
            cmd.arg("--json");
        }
        run(&mut cmd)
    };
    let o = solve("text", false);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("could not be loaded"), "{err}");
    assert!(err.contains("using MUMPS"), "{err}");
    assert!(err.contains("EFFOPT_LIBHSL"), "{err}");
    assert!(err.contains("(mumps)"), "{err}");
    let written: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("text").join("solution.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(written["linear_solver"], "mumps");
    let o = solve("json", true);
    assert_eq!(o.status.code(), Some(0));
    assert!(
        !text(&o.stderr).contains("could not be loaded"),
        "{}",
        text(&o.stderr)
    );
}

/// `robustness` says what it measured: the noise and the tolerances used, a flag's value or
/// the default for the problem's kind (a robust gripper held its object in 16 % of samples,
/// and nothing said at which noise).
#[test]
fn robustness_names_the_perturbations_it_used() {
    let dir = tempfile::tempdir().unwrap();
    let contact = triangle(dir.path(), "tri", 1.5);
    let out = dir.path().join("c");
    assert_eq!(solve_quiet(&contact, &out, &[]).status.code(), Some(0));
    let o = run(effopt()
        .arg("robustness")
        .arg(&contact)
        .arg(out.join("solution.json"))
        .args([
            "--samples",
            "20",
            "--shape",
            "0.003",
            "--gap",
            "0.004",
            "--out",
        ])
        .arg(dir.path().join("cr")));
    let said = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{said}{}", text(&o.stderr));
    assert!(said.contains("every step in contact"), "{said}");
    assert!(
        said.contains("shape 0.003, position 0.002, rotation 0.002"),
        "{said}"
    );
    assert!(said.contains("within a gap of 0.004"), "{said}");

    let grasp = auto_square(dir.path(), 1);
    let out = dir.path().join("g");
    assert_eq!(
        solve_quiet(&grasp, &out, &["--jobs", "1"]).status.code(),
        Some(0)
    );
    let o = run(effopt()
        .arg("robustness")
        .arg(&grasp)
        .arg(out.join("solution.json"))
        .args(["--samples", "20", "--rotation", "0.02", "--out"])
        .arg(dir.path().join("gr")));
    let said = text(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{said}{}", text(&o.stderr));
    assert!(said.contains("all objects: success"), "{said}");
    assert!(
        said.contains("shape 0.01, position 0.01, rotation 0.02"),
        "{said}"
    );
    assert!(said.contains("gap 0.005"), "{said}");
}

/// An unknown DOF is matched against the DOFs not listed yet: `["x", "z"]` suggests `y`, not
/// the `x` already there; `["thet"]` still suggests `theta`.
#[test]
fn an_unknown_dof_suggests_one_not_listed_yet() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(triangle(dir.path(), "tri", 1.5)).unwrap();
    for (dofs, guess) in [
        (r#"["x", "z"]"#, "(did you mean `y`?)"),
        (r#"["x", "y", "thet"]"#, "(did you mean `theta`?)"),
    ] {
        let path = dir.path().join("dof.toml");
        std::fs::write(
            &path,
            good.replacen(
                r#"dofs = ["x", "y", "theta"]"#,
                &format!("dofs = {dofs}"),
                1,
            ),
        )
        .unwrap();
        let o = run(effopt().arg("check").arg(&path));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("unknown DOF"), "{err}");
        assert!(err.contains("expected one of `x`, `y`, `theta`"), "{err}");
        assert!(err.contains(guess), "{err}");
    }
}
