//! What a new user hit: robustness of a design with automatic contacts, the exit status of a
//! grasp multi-start stopped by `--time-limit`, `--json` with `--verbose`, the grasp `--json`
//! summary alone on stdout, grasp-only flags refused on contact problems, the Hessian label
//! under `--ipopt-options`, `render` of another problem's solution, the message of a
//! float where a whole number is expected (and of a list entry, a list, a boolean), `export
//! --out` as a file or a folder, `robustness` of a design that misses its constraints, the
//! label of an unnamed grasp problem, the figures of an unusable point that leaves no
//! effector profile, and `check` on contacts whose friction cones cannot balance.

mod trial_support;

use std::path::Path;

use trial_support::{auto_square, effopt, run, solve_quiet, text, triangle};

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
