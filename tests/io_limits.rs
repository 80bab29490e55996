//! Problem-file loading, part 3: documented size limits, property tests that no text panics
//! the parser and validator, and the example problems in problems/.

mod io_common;

use effopt::io::{load_problem, LoadError, LoadOptions, Location};
use io_common::*;

// ---- limits --------------------------------------------------------------------------------

fn many_steps(n: usize) -> String {
    let mut s = String::from("kind = \"contact\"\n[effector]\ndofs = [\"theta\"]\n");
    for k in 0..n {
        s.push_str("[[steps]]\n");
        if k == 0 {
            s.push_str("object = { rectangle = [2.0, 2.0] }\n");
        }
        s.push_str("pose = [0, 0, 0]\ncontacts = [ { point = [-1, 0], tangent = [0, 1] } ]\n");
    }
    s
}

#[test]
fn too_many_steps() {
    assert!(toml(&many_steps(10_000)).is_ok());
    bad_toml(
        &many_steps(10_001),
        "steps",
        None,
        "more than the limit of 10000",
    );
}

#[test]
fn too_many_vertices() {
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        "polygon = { regular = 10001, radius = 1.0 }",
    );
    bad_toml(
        &text,
        "obstacles[0].polygon.regular",
        Some("regular = |10001"),
        "from 3 to 10000",
    );
    let verts: Vec<String> = (0..10_001)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 10_001.0;
            format!("[{}, {}]", a.cos(), a.sin())
        })
        .collect();
    let text = edit(
        CONTACT_TOML,
        "polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]",
        &format!("polygon = [{}]", verts.join(", ")),
    );
    bad_toml(&text, "obstacles[0].polygon", None, "10001 vertices");
}

#[test]
fn too_many_objects() {
    let mut text = String::from("kind = \"grasp\"\n");
    for _ in 0..101 {
        text.push_str(
            "[[objects]]\npolygon = { rectangle = [1, 1] }\n\
             contacts = [ { edge = 3, jaw = 0 }, { edge = 1, jaw = 1 } ]\n",
        );
    }
    bad_toml(
        &text,
        "objects",
        None,
        "101 objects, more than the limit of 100",
    );
}

#[test]
fn too_many_restarts() {
    let text = edit(GRASP_TOML, "restarts = 20", "restarts = 100001");
    bad_toml(&text, "restarts", Some("100001"), "from 1 to 100000");
}

#[test]
fn too_many_contacts_per_step() {
    let contacts = vec!["{ point = [0.0, 0.5], tangent = [0.0, 1.0] }"; 65].join(", ");
    let text = edit(
        CONTACT_TOML,
        "contacts = [ { point = [0.0, 0.5], tangent = [0.0, 2.0] } ]",
        &format!("contacts = [{contacts}]"),
    );
    bad_toml(
        &text,
        "steps[0].contacts",
        None,
        "65 contacts, more than the limit of 64",
    );
}

#[test]
fn oversized_file_is_refused_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(64 * 1024 * 1024 + 1).unwrap(); // sparse: no disk space used
    let e = load_problem(&path).unwrap_err();
    assert!(matches!(e, LoadError::FileTooLarge { .. }), "{e}");
    assert!(e.to_string().contains("huge.toml"));
    // Smaller limits can be asked for.
    let small = dir.path().join("small.toml");
    std::fs::write(&small, CONTACT_TOML).unwrap();
    let mut opts = LoadOptions::default();
    opts.limits.max_file_bytes = 100;
    let e = effopt::io::load_problem_with(&small, &opts).unwrap_err();
    assert!(matches!(e, LoadError::FileTooLarge { size, limit: 100, .. } if size > 100));
}

#[test]
fn location_is_one_based() {
    let text = edit(CONTACT_TOML, "kind = \"contact\"", "kind = \"contract\"");
    let e = toml(&text).unwrap_err();
    assert_eq!(e.location(), Some(Location { line: 1, column: 8 }));
    assert!(e.to_string().contains("did you mean `contact`?"), "{e}");
}

// ---- no input panics ----------------------------------------------------------------------

mod never_panics {
    use super::io_common::*;
    use effopt::io::{parse_str, Format};
    use proptest::prelude::*;
    use proptest::sample::Index;
    use std::path::Path;

    const BASES: [(&str, Format); 6] = [
        (CONTACT_TOML, Format::Toml),
        (CONTACT_JSON, Format::Json),
        (QUALITY_TOML, Format::Toml),
        (QUALITY_JSON, Format::Json),
        (GRASP_TOML, Format::Toml),
        (GRASP_JSON, Format::Json),
    ];

    /// Numbers that stress validation: zeros, signs, extremes, overflow, non-finite literals.
    const NUMBERS: [&str; 16] = [
        "0",
        "-0.0",
        "1",
        "-1",
        "2",
        "0.5",
        "1.5",
        "-1e-320",
        "1e308",
        "-1e308",
        "1e400",
        "9223372036854775808",
        "-9223372036854775809",
        "nan",
        "inf",
        "64",
    ];

    fn parse(text: &str, format: Format) {
        // The error's text and location must be computable too.
        if let Err(e) = parse_str(text, format, Path::new("fuzz")) {
            let _ = (e.to_string(), e.location(), e.field());
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        #[test]
        fn mutated_problem_texts(
            base in 0usize..6,
            edits in prop::collection::vec(
                (any::<Index>(), 0u8..3, "[\\[\\]{}=,:\"0-9a-z_.\\- \n]{0,8}"),
                1..6,
            ),
        ) {
            let (text, format) = BASES[base];
            let mut t = text.to_owned();
            for (at, op, s) in edits {
                let i = at.index(t.len() + 1);
                match op {
                    0 => t.insert_str(i, &s),
                    1 => t.replace_range(i..(i + s.len()).min(t.len()), ""),
                    _ => t.replace_range(i..(i + s.len()).min(t.len()), &s),
                }
            }
            parse(&t, format);
        }

        #[test]
        fn numbers_replaced(base in 0usize..6, picks in prop::collection::vec((any::<Index>(), 0usize..16), 1..8)) {
            let (text, format) = BASES[base];
            // Replace whole numeric tokens, so that the syntax stays mostly valid and the
            // validator sees extreme values in every field.
            let mut tokens: Vec<(usize, usize)> = Vec::new();
            let b = text.as_bytes();
            let mut i = 0;
            while i < b.len() {
                if b[i].is_ascii_digit() || (b[i] == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
                    let s = i;
                    while i < b.len() && (b[i].is_ascii_alphanumeric() || b"+-.".contains(&b[i])) {
                        i += 1;
                    }
                    tokens.push((s, i));
                } else {
                    i += 1;
                }
            }
            let mut chosen: Vec<((usize, usize), &str)> =
                picks.iter().map(|(at, n)| (tokens[at.index(tokens.len())], NUMBERS[*n])).collect();
            chosen.sort_by_key(|c| std::cmp::Reverse(c.0 .0));
            chosen.dedup_by_key(|c| c.0 .0);
            let mut t = text.to_owned();
            for ((s, e), n) in chosen {
                t.replace_range(s..e, n);
            }
            parse(&t, format);
        }

        #[test]
        fn arbitrary_texts(s in "\\PC{0,300}") {
            parse(&s, Format::Toml);
            parse(&s, Format::Json);
        }
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let deep = format!(
            "kind = \"contact\"\nx = {}{}",
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        parse(&deep, Format::Toml);
        let deep = format!(
            "{{\"kind\": \"contact\", \"x\": {}{}}}",
            "[".repeat(100_000),
            "]".repeat(100_000)
        );
        parse(&deep, Format::Json);
    }
}

#[test]
fn contact_check_budget() {
    let mut opts = LoadOptions::default();
    // One contact against a 4-vertex object per step: two steps fit, the third does not.
    opts.limits.max_contact_checks = 8;
    let text = many_steps(3);
    let e = effopt::io::parse_str_with(&text, effopt::io::Format::Toml, "p.toml".as_ref(), &opts)
        .unwrap_err();
    check(&e, &text, "steps[2]", None, "max_contact_checks");
}

#[test]
fn total_vertex_budget() {
    let mut opts = LoadOptions::default();
    // The square (shared by all steps, counted once) has 4 vertices, the obstacle 3.
    opts.limits.max_total_vertices = 6;
    let e = effopt::io::parse_str_with(
        CONTACT_TOML,
        effopt::io::Format::Toml,
        "p.toml".as_ref(),
        &opts,
    )
    .unwrap_err();
    check(
        &e,
        CONTACT_TOML,
        "obstacles[0].polygon",
        Some("polygon = |[[3.0"),
        "max_total_vertices",
    );
    opts.limits.max_total_vertices = 7;
    assert!(effopt::io::parse_str_with(
        CONTACT_TOML,
        effopt::io::Format::Toml,
        "p.toml".as_ref(),
        &opts
    )
    .is_ok());
}

/// A 9000-vertex TOML vertex list around `center` with vertices 0 and 1 swapped, so that its
/// edges cross: validating it would refuse it as not simple.
fn crossed_9000_gon(center: [f64; 2]) -> String {
    let n = 9000;
    let mut v: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            [center[0] + a.cos(), center[1] + a.sin()]
        })
        .collect();
    v.swap(0, 1);
    let items: Vec<String> = v
        .iter()
        .map(|p| format!("[{:?}, {:?}]", p[0], p[1]))
        .collect();
    format!("[{}]", items.join(", "))
}

/// A contact problem whose step object is a crossed 4-gon (the first polygon validation would
/// reach) with the given obstacles.
fn contact_with_obstacles(obstacles: &[String]) -> String {
    let mut s = String::from(
        "kind = \"contact\"\n[effector]\ndofs = [\"theta\"]\n\
         [[steps]]\nobject = [[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 1.0]]\n\
         pose = [0, 0, 0]\ncontacts = [ { point = [2, 1], tangent = [0, 1] } ]\n\
         [[steps]]\npose = [0, 0, 0]\ncontacts = [ { point = [2, 1], tangent = [0, 1] } ]\n",
    );
    for o in obstacles {
        s.push_str(&format!("[[obstacles]]\npolygon = {o}\n"));
    }
    s
}

#[test]
fn total_vertices_are_refused_before_any_polygon_is_validated() {
    let big: Vec<String> = (0..6)
        .map(|i| crossed_9000_gon([10.0 * (i + 1) as f64, 10.0]))
        .collect();
    // 4 + 6 x 9000 = 54 004 vertices: refused at the sixth obstacle for the total, not at the
    // crossed step object or the crossed first obstacle, which validation would reach first.
    let text = contact_with_obstacles(&big);
    let msg = bad_toml(
        &text,
        "obstacles[5].polygon",
        None,
        "distinct polygons have more than 50000 vertices in all",
    );
    assert!(msg.contains("max_total_vertices"), "{msg}");
    // The same polygons within the total: validation reaches the crossed step object.
    bad_toml(
        &contact_with_obstacles(&big[..5]),
        "steps[0].object",
        None,
        "not simple",
    );
    // Shorthands count `regular = n` without being generated.
    let regular: Vec<String> = (0..6)
        .map(|i| {
            format!(
                "{{ regular = 9000, radius = 1.0, center = [{}.0, 10.0] }}",
                10 * (i + 1)
            )
        })
        .collect();
    bad_toml(
        &contact_with_obstacles(&regular),
        "obstacles[5].polygon",
        None,
        "max_total_vertices",
    );
}

#[test]
fn total_vertices_of_grasp_objects_are_refused_before_any_polygon_is_validated() {
    for kind in ["grasp", "grasp-quality"] {
        let file = |n: usize| {
            let mut s = format!("kind = \"{kind}\"\n");
            for i in 0..n {
                s.push_str(&format!(
                    "[[objects]]\npolygon = {}\n\
                     contacts = [ {{ edge = 0, t = 0.5, jaw = 0 }}, {{ edge = 4500, t = 0.5, jaw = 1 }} ]\n",
                    crossed_9000_gon([0.0, 10.0 * i as f64])
                ));
            }
            s
        };
        // 6 x 9000 = 54 000 vertices.
        bad_toml(&file(6), "objects[5].polygon", None, "max_total_vertices");
        bad_toml(&file(5), "objects[0].polygon", None, "not simple");
        // Many objects over the total long before the object count limit.
        bad_toml(&file(20), "objects[5].polygon", None, "max_total_vertices");
    }
}

#[test]
fn cli_refuses_the_total_with_status_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    let big: Vec<String> = (0..6)
        .map(|i| crossed_9000_gon([10.0 * (i + 1) as f64, 10.0]))
        .collect();
    std::fs::write(&path, contact_with_obstacles(&big)).unwrap();
    let out = dir.path().join("out");
    let output = assert_cmd::Command::cargo_bin("effopt")
        .unwrap()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains(": obstacles[5].polygon: ") && stderr.contains("max_total_vertices"),
        "{stderr}"
    );
    assert!(!out.exists(), "an output folder was created: {stderr}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn every_example_problem_loads() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("problems");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if effopt::io::Format::from_path(&path).is_some() {
            load_problem(&path).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n > 0, "no problem files in {}", dir.display());
}
