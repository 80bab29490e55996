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
