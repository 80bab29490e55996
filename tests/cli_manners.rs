//! The command line's manners: flags that do not apply to a problem's kind are refused, `--json`
//! prints one JSON object, `-` reads stdin with `--format`, `-o -` is refused, `--version`
//! names Ipopt, and `check --figure` draws a preview that resvg renders.

use std::io::Write;
use std::process::{Command, Output, Stdio};

fn effopt() -> Command {
    Command::new(env!("CARGO_BIN_EXE_effopt"))
}

fn run(cmd: &mut Command) -> Output {
    cmd.output().expect("effopt runs")
}

/// Runs `cmd` with `stdin` piped in.
fn run_with_stdin(cmd: &mut Command, stdin: &str) -> Output {
    let mut child = cmd
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("effopt starts");
    // A command that refuses its arguments exits without reading stdin: the write then ends
    // with a broken pipe, which is that refusal's normal course, not a failure of the test.
    if let Err(e) = child.stdin.take().unwrap().write_all(stdin.as_bytes()) {
        assert_eq!(e.kind(), std::io::ErrorKind::BrokenPipe, "{e}");
    }
    child.wait_with_output().unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// The single JSON object on stdout (fails on anything else).
fn one_json(o: &Output) -> serde_json::Value {
    let out = text(&o.stdout);
    assert_eq!(out.trim().lines().count(), 1, "one line: {out}");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("{e}: {out}"))
}

#[test]
fn grasp_only_flags_on_a_contact_problem_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    for flags in [
        &["--jobs", "2"][..],
        &["--shard", "0/2"],
        &["--jaw-keepout"],
    ] {
        let out = dir.path().join("out");
        let o = run(effopt()
            .args(["solve", "problems/cam.toml", "--out"])
            .arg(&out)
            .args(flags));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(flags[0]), "{flags:?}: {err}");
        assert!(err.contains("grasp problems only"), "{err}");
        assert!(!out.exists(), "nothing written for {flags:?}");
    }
}

#[test]
fn contact_only_flags_on_a_grasp_problem_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    for flags in [
        &["--smoothed-first", "0.1"][..],
        &["--ipopt-options", "x.opt"],
    ] {
        let o = run(effopt()
            .args(["solve", "problems/grasp-compact.toml", "--out"])
            .arg(dir.path().join("out"))
            .args(flags));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{flags:?}: {err}");
        assert!(err.contains(flags[0]), "{flags:?}: {err}");
        assert!(err.contains("contact problems only"), "{err}");
    }
}

#[test]
fn solve_json_prints_one_object_and_verify_json_agrees() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cam");
    let o = run(effopt()
        .args([
            "solve",
            "problems/cam.toml",
            "--no-figures",
            "--json",
            "--out",
        ])
        .arg(&out));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = one_json(&o);
    let p = &v["problems"][0];
    assert_eq!(v["problems"].as_array().unwrap().len(), 1, "{v}");
    assert_eq!(p["kind"], "contact");
    assert_eq!(p["status"], "solved");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    assert_eq!(p["objective"], written["objective"]);
    assert_eq!(p["max_violation"], written["max_violation"]);
    assert_eq!(p["iterations"], written["iterations"]);

    let o = run(effopt()
        .args(["verify", "problems/cam.toml"])
        .arg(out.join("solution.json"))
        .arg("--json"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = one_json(&o);
    assert_eq!(v["passed"], true, "{v}");
    assert_eq!(v["kind"], "contact");
    assert_eq!(v["max_violation"]["written"], written["max_violation"]);
    assert!(
        v["families"]["continuity (2.1)"]["violation"]
            .as_f64()
            .unwrap()
            <= 1e-8
    );
    assert_eq!(v["mismatches"].as_array().unwrap().len(), 0);

    // A tampered objective is a mismatch, in the JSON too (exit 3).
    let mut bad = written.clone();
    bad["objective"] = serde_json::json!(1.0);
    let bad_path = dir.path().join("bad.json");
    std::fs::write(&bad_path, bad.to_string()).unwrap();
    let o = run(effopt()
        .args(["verify", "problems/cam.toml"])
        .arg(&bad_path)
        .arg("--json"));
    assert_eq!(o.status.code(), Some(3));
    let v = one_json(&o);
    assert_eq!(v["passed"], false);
    assert!(v["mismatches"][0].as_str().unwrap().contains("objective"));
}

#[test]
fn a_dash_reads_stdin_with_format_and_is_refused_without() {
    let cam = std::fs::read_to_string("problems/cam.toml").unwrap();
    let o = run_with_stdin(
        effopt().args(["check", "-", "--format", "toml", "--json"]),
        &cam,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v = one_json(&o);
    assert_eq!(v["file"], "<stdin>");
    assert_eq!(v["steps"], 11);

    let o = run_with_stdin(effopt().args(["check", "-"]), &cam);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--format"), "{}", text(&o.stderr));

    // JSON on stdin, through expand's --input-format, gives the same canonical text.
    let json =
        text(&run(effopt().args(["expand", "problems/cam.toml", "--format", "json"])).stdout);
    let from_stdin = run_with_stdin(
        effopt().args(["expand", "-", "--input-format", "json"]),
        &json,
    );
    assert_eq!(
        from_stdin.status.code(),
        Some(0),
        "{}",
        text(&from_stdin.stderr)
    );
    let from_file = run(effopt().args(["expand", "problems/cam.toml"]));
    assert_eq!(from_stdin.stdout, from_file.stdout);

    // solve reads stdin once and writes its copy as problem.toml.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = run_with_stdin(
        effopt()
            .args([
                "solve",
                "-",
                "--format",
                "toml",
                "--quiet",
                "--no-figures",
                "--out",
            ])
            .arg(&out),
        &cam,
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(out.join("problem.toml")).unwrap(),
        cam
    );
    assert!(out.join("solution.json").is_file());
}

#[test]
fn out_dash_is_refused_and_no_file_named_dash_is_made() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(effopt()
        .current_dir(dir.path())
        .arg("solve")
        .arg(std::fs::canonicalize("problems/cam.toml").unwrap())
        .args(["-o", "-"]));
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--json"), "{}", text(&o.stderr));
    assert!(!dir.path().join("-").exists());
}

#[test]
fn version_names_the_ipopt_linked() {
    let o = run(effopt().arg("--version"));
    assert_eq!(o.status.code(), Some(0));
    let v = text(&o.stdout);
    assert!(
        v.starts_with(&format!("effopt {}", env!("CARGO_PKG_VERSION"))),
        "{v}"
    );
    assert!(v.contains("(Ipopt 3."), "{v}");
}

/// Renders an SVG with resvg (kept as `name.png` in `$EFFOPT_RENDER_OUT` when that is set);
/// returns how many pixels are not white.
fn inked_pixels(svg: &str, name: &str) -> usize {
    let keep = std::env::var_os("EFFOPT_RENDER_OUT");
    let mut options = resvg::usvg::Options::default();
    if keep.is_some() {
        // Labels drawn only for images kept for people (text shaping needs the fonts).
        let db = std::sync::Arc::make_mut(&mut options.fontdb);
        db.load_system_fonts();
        db.set_sans_serif_family("DejaVu Sans");
    }
    let tree = resvg::usvg::Tree::from_str(svg, &options).expect("resvg parses the preview");
    let size = tree.size();
    let scale = 1200.0 / size.width();
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(1200, (size.height() * scale).ceil() as u32).unwrap();
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    if let Some(dir) = keep {
        pixmap
            .save_png(std::path::Path::new(&dir).join(format!("{name}.png")))
            .unwrap();
    }
    pixmap
        .pixels()
        .iter()
        .filter(|p| p.red() < 250 || p.green() < 250 || p.blue() < 250)
        .count()
}

#[test]
fn check_figure_draws_contact_and_grasp_previews_with_numbered_labels() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str]); 2] = [
        (
            "problems/box-tipping.toml",
            &["v0", "v3", "e0", "e3", "c0", "k = 0", "k = 20"],
        ),
        (
            "problems/grasp-compact.toml",
            &[
                "object 0",
                "object 3",
                "e0",
                "v0",
                "c0",
                "jaw 0 (left) contacts",
            ],
        ),
    ];
    for (file, labels) in cases {
        let svg_path = dir.path().join("preview.svg");
        let o = run(effopt().args(["check", file, "--figure"]).arg(&svg_path));
        assert_eq!(o.status.code(), Some(0), "{file}: {}", text(&o.stderr));
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        for l in labels {
            assert!(svg.contains(&format!(">{l}<")), "{file}: label {l}");
        }
        let name = file
            .trim_start_matches("problems/")
            .trim_end_matches(".toml");
        assert!(
            inked_pixels(&svg, name) > 1000,
            "{file}: the preview draws something"
        );
    }
    // Red and orange contacts: both jaws appear in the grasp preview.
    let svg = std::fs::read_to_string(dir.path().join("preview.svg")).unwrap();
    assert!(svg.contains("#d21e1e") && svg.contains("#ff8c00"));

    let o = run(effopt()
        .args([
            "check",
            "problems/cam.toml",
            "problems/box-tipping.toml",
            "--figure",
        ])
        .arg(dir.path().join("two.svg")));
    assert_eq!(o.status.code(), Some(2), "one problem per figure");
    let o = run(effopt()
        .args(["check", "problems/quality-square.toml", "--figure"])
        .arg(dir.path().join("q.svg")));
    assert_eq!(
        o.status.code(),
        Some(2),
        "grasp-quality files have no preview"
    );
}

#[test]
fn grasp_solve_and_verify_json_print_one_object_each() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string("problems/grasp-compact.toml").unwrap();
    let small: String = text
        .lines()
        .map(|l| {
            if l.starts_with("restarts =") {
                "restarts = 2"
            } else if l.starts_with("keep =") {
                "keep = 2"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let problem = dir.path().join("small.toml");
    std::fs::write(&problem, small).unwrap();
    let out = dir.path().join("out");
    let o = run(effopt()
        .arg("solve")
        .arg(&problem)
        .args(["--no-figures", "--quiet", "--jobs", "1", "--json", "--out"])
        .arg(&out));
    let v = one_json(&o);
    let p = &v["problems"][0];
    assert_eq!(p["kind"], "grasp", "{v}");
    assert_eq!(p["runs"], 2, "{v}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("solution.json")).unwrap()).unwrap();
    assert_eq!(
        p["kept"].as_u64(),
        Some(written["solutions"].as_array().unwrap().len() as u64)
    );
    assert_eq!(p["cost"], written["solutions"][0]["cost"], "{v}");

    let o = run(effopt()
        .arg("verify")
        .arg(&problem)
        .arg(out.join("solution.json"))
        .arg("--json"));
    let v = one_json(&o);
    assert_eq!(v["kind"], "grasp");
    assert_eq!(v["designs"].as_array().unwrap().len(), 2, "{v}");
    assert_eq!(v["passed"] == true, o.status.code() == Some(0), "{v}");
}
