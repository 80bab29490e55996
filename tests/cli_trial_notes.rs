//! What a new user hit, second trial: a usable gripper whose jaws interpenetrate (solve,
//! `--json` and export name it), a number written as text, `--linear-solver ldl` without its
//! library, what `robustness` perturbed, and the DOF an unknown name suggests.

mod trial_support;

use trial_support::{auto_square, effopt, run, solve_quiet, text, triangle};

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
