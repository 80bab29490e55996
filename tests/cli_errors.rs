//! `effopt solve FILE --out DIR` on bad input (issue 7): exit status 2, a message naming the
//! file, the field path and the line:column of the offending value, and nothing written.
//!
//! Each case edits one valid base text (checked valid by `base_texts_are_valid`) so that the
//! edit is the only reason for the refusal.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

/// A valid contact problem: a 3 x 3 square, N_t = 3, N_c = 2 (contact 0 slides left along the
/// bottom edge, contact 1 up the left edge), one obstacle, one cost term.
const CONTACT: &str = r#"kind = "contact"
name = "base"

[effector]
dofs = ["x", "y", "theta"]
start = [0.0, 0.0, 0.0]
max_speed = 1.0
max_turn_rate = 0.5

[[steps]]
object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { point = [3.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 0.0], tangent = [0.0, 1.0] } ]

[[steps]]
pose = [0.0, 0.1, 0.0]
h = 0.5
contacts = [ { point = [2.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 1.0], tangent = [0.0, 1.0] } ]

[[steps]]
pose = [0.0, 0.2, 0.0]
contacts = [ { point = [1.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 2.0], tangent = [0.0, 1.0] } ]

[[steps]]
pose = [0.0, 0.3, 0.0]
contacts = [ { point = [0.5, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 3.0], tangent = [0.0, 1.0] } ]

[[obstacles]]
polygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]

[[cost]]
term = "proximity"
weight = 1.0

[solver]
parameterization = "auto"
max_iterations = 100
tolerance = 1e-6
"#;

/// A valid grasp design problem.
const GRASP: &str = r#"kind = "grasp"
friction = 0.3
preload = 1.0
cost = "compact"
cost_weight = 1.0
restarts = 4
keep = 2
seed = 1

[[objects]]
polygon = [[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { edge = 0, jaw = 0, t = 0.5 }, { edge = 2, jaw = 1 } ]
"#;

/// A valid grasp-quality evaluation.
const QUALITY: &str = r#"kind = "grasp-quality"
friction = 0.3
preload = 1.0

[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
contacts = [ { edge = 3, t = 0.5, jaw = 0 }, { edge = 1, t = 0.5, jaw = 1 } ]
"#;

/// The contact problem in JSON.
const CONTACT_JSON: &str = r#"{
  "kind": "contact",
  "effector": {"dofs": ["x", "theta"]},
  "steps": [
    {"object": [[0, 0], [1, 0], [1, 1], [0, 1]], "pose": [0, 0, 0],
     "contacts": [{"point": [0, 0.5], "tangent": [0, 1]}]},
    {"pose": [0, 0.1, 0], "h": 0.5,
     "contacts": [{"point": [0, 0.6], "tangent": [0, 1]}]}
  ]
}
"#;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// `text` with `from` (which must occur exactly once) replaced by `to`.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} is not unique");
    text.replacen(from, to, 1)
}

/// `line:column` (1-based, characters) of `needle` in `text`; the needle must occur exactly
/// once (without its `|`), and a `|` in it marks the position meant (default: its start).
fn loc(text: &str, needle: &str) -> String {
    let mark = needle.find('|').unwrap_or(0);
    let plain = needle.replacen('|', "", 1);
    assert_eq!(text.matches(&plain).count(), 1, "{plain:?} is not unique");
    let at = text.find(&plain).unwrap() + mark;
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    format!("{line}:{col}")
}

/// Every file below `dir`, relative, sorted.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

/// Runs `effopt solve` on the files (name, text) written to a fresh folder with `--out
/// DIR/out`; asserts exit status 2, empty stdout, and that the folder holds exactly the
/// inputs afterwards (no output folder, no temporary file). Returns stderr and the folder.
fn solve_refused(files: &[(&str, &str)]) -> (String, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let mut cmd = effopt();
    cmd.arg("solve");
    for (name, text) in files {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        cmd.arg(&path);
    }
    let out = dir.path().join("out");
    let output = cmd.arg("--out").arg(&out).output().unwrap();
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(output.stdout.is_empty(), "{:?}", output.stdout);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let mut inputs: Vec<PathBuf> = files.iter().map(|(n, _)| PathBuf::from(n)).collect();
    inputs.sort();
    assert_eq!(
        files_under(dir.path()),
        inputs,
        "something was written: {stderr}"
    );
    (stderr, dir)
}

/// Asserts `effopt solve` refuses `text` (written as `name`) with a message
/// `FILE:LINE:COLUMN: FIELD: ...` containing `words`; `at` locates the value (see [`loc`]).
fn refused(name: &str, text: &str, field: &str, at: &str, words: &str) -> String {
    let (stderr, dir) = solve_refused(&[(name, text)]);
    let file = dir.path().join(name);
    let head = format!("{}:{}: {field}: ", file.display(), loc(text, at));
    assert!(stderr.contains(&head), "{stderr:?} lacks {head:?}");
    assert!(stderr.contains(words), "{stderr:?} lacks {words:?}");
    stderr
}

/// A syntax error: `FILE:LINE:COLUMN: syntax error`.
fn refused_syntax(name: &str, text: &str, at: &str) -> String {
    let (stderr, dir) = solve_refused(&[(name, text)]);
    let head = format!(
        "{}:{}: syntax error",
        dir.path().join(name).display(),
        loc(text, at)
    );
    assert!(stderr.contains(&head), "{stderr:?} lacks {head:?}");
    stderr
}

fn contact(from: &str, to: &str) -> String {
    edit(CONTACT, from, to)
}

fn grasp(from: &str, to: &str) -> String {
    edit(GRASP, from, to)
}

#[test]
fn base_texts_are_valid() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("c.toml", CONTACT),
        ("g.toml", GRASP),
        ("q.toml", QUALITY),
        ("c.json", CONTACT_JSON),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
        effopt()
            .arg("check")
            .arg(dir.path().join(name))
            .assert()
            .success();
    }
}

// ---- syntax ----------------------------------------------------------------------------------

#[test]
fn toml_syntax_error() {
    let text = contact("h = 0.5", "h = = 0.5");
    refused_syntax("p.toml", &text, "h = |= 0.5");
}

#[test]
fn toml_unclosed_array() {
    let text = contact("pose = [0.0, 0.3, 0.0]", "pose = [0.0, 0.3, 0.0");
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains("p.toml:") && stderr.contains("syntax error"),
        "{stderr}"
    );
}

#[test]
fn toml_duplicate_key() {
    let text = contact("h = 0.5", "h = 0.5\nh = 0.6");
    refused_syntax("p.toml", &text, "|h = 0.6");
}

#[test]
fn json_syntax_error() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5,", "\"h\": 0.5,,");
    let stderr = solve_refused(&[("p.json", &text)]).0;
    assert!(
        stderr.contains("p.json:7:") && stderr.contains("syntax error"),
        "{stderr}"
    );
}

#[test]
fn json_nan_literal_is_a_syntax_error() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"h\": NaN");
    let stderr = solve_refused(&[("p.json", &text)]).0;
    assert!(
        stderr.contains("p.json:7:") && stderr.contains("syntax error"),
        "{stderr}"
    );
}

// ---- kind ------------------------------------------------------------------------------------

#[test]
fn wrong_kind_with_hint() {
    let text = contact("kind = \"contact\"", "kind = \"contakt\"");
    refused(
        "p.toml",
        &text,
        "kind",
        "|\"contakt\"",
        "did you mean `contact`",
    );
}

#[test]
fn kind_of_wrong_type() {
    let text = contact("kind = \"contact\"", "kind = 3");
    refused("p.toml", &text, "kind", "kind = |3", "not a string");
}

#[test]
fn missing_kind() {
    let text = contact("kind = \"contact\"\n", "");
    refused("p.toml", &text, "(top level)", "|name", "`kind` is missing");
}

// ---- steps and objects -----------------------------------------------------------------------

#[test]
fn missing_steps() {
    let text = format!(
        "{}[solver]\nmax_iterations = 5\n",
        &CONTACT[..CONTACT.find("[[steps]]").unwrap()]
    );
    refused(
        "p.toml",
        &text,
        "steps",
        "|kind",
        "required field `steps` is missing",
    );
}

#[test]
fn empty_steps() {
    let head = &CONTACT[..CONTACT.find("[effector]").unwrap()];
    let tail = &CONTACT[CONTACT.find("[effector]").unwrap()..CONTACT.find("[[steps]]").unwrap()];
    let text = format!("{head}steps = []\n{tail}");
    refused("p.toml", &text, "steps", "steps = |[]", "0 steps given");
}

#[test]
fn one_step_is_n_t_zero() {
    let cut = CONTACT.find("[[steps]]\npose = [0.0, 0.1").unwrap();
    let text = CONTACT[..cut].to_string();
    refused("p.toml", &text, "steps", "|[[steps]]", "N_t = 0");
}

#[test]
fn different_contact_counts() {
    let text = contact(
        "contacts = [ { point = [1.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 2.0], tangent = [0.0, 1.0] } ]",
        "contacts = [ { point = [1.0, 0.0], tangent = [-1.0, 0.0] } ]",
    );
    refused(
        "p.toml",
        &text,
        "steps[2].contacts",
        "|[ { point = [1.0, 0.0]",
        "step 2 has 1 contacts but step 0 has 2",
    );
}

#[test]
fn no_contacts() {
    let text = contact(
        "contacts = [ { point = [3.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 0.0], tangent = [0.0, 1.0] } ]",
        "contacts = []",
    );
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(stderr.contains(": steps[0].contacts: "), "{stderr}");
}

#[test]
fn grasp_missing_objects() {
    let text = GRASP[..GRASP.find("[[objects]]").unwrap()].to_string();
    refused(
        "g.toml",
        &text,
        "objects",
        "|kind",
        "required field `objects` is missing",
    );
}

#[test]
fn grasp_empty_objects() {
    let text = format!(
        "{}objects = []\n",
        &GRASP[..GRASP.find("[[objects]]").unwrap()]
    );
    refused("g.toml", &text, "objects", "objects = |[]", "no objects");
}

// ---- numbers ---------------------------------------------------------------------------------

#[test]
fn zero_tangent() {
    let text = contact(
        "{ point = [0.0, 3.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 3.0], tangent = [0.0, 0.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[3].contacts[1].tangent",
        "[0.0, 3.0], tangent = |[0.0, 0.0]",
        "zero length",
    );
}

#[test]
fn zero_motion_direction() {
    let text = contact(
        "term = \"proximity\"",
        "term = \"motion\"\ndirection = [0, 0]",
    );
    refused(
        "p.toml",
        &text,
        "cost[0].direction",
        "|[0, 0]",
        "zero length",
    );
}

#[test]
fn zero_rectangle_width() {
    let text = contact(
        "polygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "polygon = { rectangle = [0.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon.rectangle[0]",
        "rectangle = [|0.0, 1.0]",
        "width is 0",
    );
}

#[test]
fn zero_tolerance() {
    let text = contact("tolerance = 1e-6", "tolerance = 0.0");
    refused(
        "p.toml",
        &text,
        "solver.tolerance",
        "tolerance = |0.0",
        "tolerance > 0",
    );
}

#[test]
fn zero_preload() {
    let text = grasp("preload = 1.0", "preload = 0.0");
    refused("g.toml", &text, "preload", "preload = |0.0", "preload > 0");
}

#[test]
fn nan_in_a_pose() {
    let text = contact("pose = [0.0, 0.2, 0.0]", "pose = [0.0, nan, 0.0]");
    refused(
        "p.toml",
        &text,
        "steps[2].pose[1]",
        "|nan",
        "NaN or infinite",
    );
}

#[test]
fn infinity_in_a_rate_limit() {
    let text = contact("max_speed = 1.0", "max_speed = inf");
    refused(
        "p.toml",
        &text,
        "effector.max_speed",
        "|inf",
        "NaN or infinite",
    );
}

#[test]
fn minus_infinity_in_a_contact_point() {
    let text = contact("point = [2.0, 0.0]", "point = [-inf, 0.0]");
    refused(
        "p.toml",
        &text,
        "steps[1].contacts[0].point[0]",
        "|-inf",
        "NaN or infinite",
    );
}

#[test]
fn overflowing_literal() {
    let text = contact("max_turn_rate = 0.5", "max_turn_rate = 1e400");
    refused(
        "p.toml",
        &text,
        "effector.max_turn_rate",
        "|1e400",
        "NaN or infinite",
    );
}

#[test]
fn nan_in_a_grasp_file() {
    let text = grasp("friction = 0.3", "friction = nan");
    refused("g.toml", &text, "friction", "|nan", "NaN or infinite");
}

#[test]
fn overflowing_number_in_json() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"h\": 1e400");
    let stderr = solve_refused(&[("p.json", &text)]).0;
    assert!(stderr.contains("p.json:7:"), "{stderr}");
}

#[test]
fn number_of_wrong_type() {
    let text = contact("h = 0.5", "h = \"one\"");
    refused(
        "p.toml",
        &text,
        "steps[1].h",
        "h = |\"one\"",
        "invalid type",
    );
}

#[test]
fn float_where_an_integer_is_expected() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 2.0, jaw = 1 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[1].edge",
        "edge = |2.0",
        "invalid type",
    );
}

// ---- polygons --------------------------------------------------------------------------------

#[test]
fn polygon_with_two_vertices() {
    let text = contact(
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]",
        "object = [[0.0, 0.0], [3.0, 0.0]]",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].object",
        "object = |[[",
        "2 vertices",
    );
}

#[test]
fn polygon_with_a_repeated_vertex() {
    let text = contact(
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "[[5.0, 0.0], [6.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon[2]",
        "[6.0, 0.0], |[6.0, 0.0]",
        "repeats vertex 1",
    );
}

#[test]
fn polygon_closed_by_repeating_the_first_vertex() {
    let text = contact(
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0], [5.0, 0.0]]",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon[3]",
        "[5.5, 1.0], |[5.0, 0.0]",
        "repeats vertex 0",
    );
}

#[test]
fn polygon_with_zero_area() {
    let text = contact(
        "[[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "[[5.0, 0.0], [6.0, 0.0], [7.0, 0.0]]",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon",
        "|[[5.0, 0.0]",
        "zero area",
    );
}

#[test]
fn self_intersecting_polygon() {
    let text = contact(
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]",
        "object = [[0.0, 0.0], [3.0, 3.0], [3.0, 0.0], [0.0, 3.0]]",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].object",
        "object = |[[",
        "not simple",
    );
}

#[test]
fn grasp_polygon_with_two_vertices() {
    let text = grasp(
        "[[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]]",
        "[[0.0, 0.0], [0.0, 2.0]]",
    );
    refused(
        "g.toml",
        &text,
        "objects[0].polygon",
        "polygon = |[[",
        "2 vertices",
    );
}

// ---- DOFs, h, limits, weights ----------------------------------------------------------------

#[test]
fn unknown_dof_with_hint() {
    let text = contact(
        "dofs = [\"x\", \"y\", \"theta\"]",
        "dofs = [\"x\", \"y\", \"thet\"]",
    );
    refused(
        "p.toml",
        &text,
        "effector.dofs[2]",
        "|\"thet\"",
        "did you mean `theta`",
    );
}

#[test]
fn empty_dof_list() {
    let text = contact("dofs = [\"x\", \"y\", \"theta\"]", "dofs = []");
    refused(
        "p.toml",
        &text,
        "effector.dofs",
        "dofs = |[]",
        "DOF list is empty",
    );
}

#[test]
fn repeated_dof() {
    let text = contact("dofs = [\"x\", \"y\", \"theta\"]", "dofs = [\"x\", \"x\"]");
    refused(
        "p.toml",
        &text,
        "effector.dofs[1]",
        "\"x\", |\"x\"",
        "listed twice",
    );
}

#[test]
fn zero_h() {
    let text = contact("h = 0.5", "h = 0.0");
    refused("p.toml", &text, "steps[1].h", "h = |0.0", "h > 0");
}

#[test]
fn negative_h() {
    let text = contact("h = 0.5", "h = -1.0");
    refused("p.toml", &text, "steps[1].h", "h = |-1.0", "h > 0");
}

#[test]
fn negative_speed_limit() {
    let text = contact("max_speed = 1.0", "max_speed = -1.0");
    refused(
        "p.toml",
        &text,
        "effector.max_speed",
        "max_speed = |-1.0",
        ">= 0",
    );
}

#[test]
fn negative_turn_rate_limit() {
    let text = contact("max_turn_rate = 0.5", "max_turn_rate = -0.5");
    refused("p.toml", &text, "effector.max_turn_rate", "|-0.5", ">= 0");
}

#[test]
fn negative_cost_weight() {
    let text = contact("weight = 1.0", "weight = -1.0");
    refused(
        "p.toml",
        &text,
        "cost[0].weight",
        "weight = |-1.0",
        "weight >= 0",
    );
}

#[test]
fn negative_friction() {
    let text = grasp("friction = 0.3", "friction = -0.3");
    refused("g.toml", &text, "friction", "|-0.3", ">= 0");
}

#[test]
fn negative_gripper_cost_weight() {
    let text = grasp("cost_weight = 1.0", "cost_weight = -1.0");
    refused("g.toml", &text, "cost_weight", "|-1.0", ">= 0");
}

#[test]
fn negative_seed() {
    let text = grasp("seed = 1", "seed = -1");
    refused("g.toml", &text, "seed", "seed = |-1", "out of range");
}

// ---- names -----------------------------------------------------------------------------------

#[test]
fn unknown_cost_term_with_hint() {
    let text = contact("term = \"proximity\"", "term = \"proximty\"");
    refused(
        "p.toml",
        &text,
        "cost[0].term",
        "|\"proximty\"",
        "did you mean `proximity`",
    );
}

#[test]
fn unknown_gripper_cost_with_hint() {
    let text = grasp("cost = \"compact\"", "cost = \"compakt\"");
    refused(
        "g.toml",
        &text,
        "cost",
        "|\"compakt\"",
        "did you mean `compact`",
    );
}

#[test]
fn unknown_parameterization_with_hint() {
    let text = contact("parameterization = \"auto\"", "parameterization = \"ful\"");
    refused(
        "p.toml",
        &text,
        "solver.parameterization",
        "|\"ful\"",
        "did you mean `full`",
    );
}

#[test]
fn unknown_field_in_a_contact_with_hint() {
    let text = contact(
        "{ point = [0.0, 3.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 3.0], tangnet = [0.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[3].contacts[1].tangnet",
        "[0.0, 3.0], |tangnet",
        "did you mean `tangent`",
    );
}

#[test]
fn unknown_field_in_a_table_with_hint() {
    let text = contact("max_speed = 1.0", "max_sped = 1.0");
    refused(
        "p.toml",
        &text,
        "effector.max_sped",
        "|max_sped",
        "did you mean `max_speed`",
    );
}

#[test]
fn unknown_field_without_a_close_name_has_no_hint() {
    let text = contact("name = \"base\"", "colour = \"red\"");
    let msg = refused(
        "p.toml",
        &text,
        "colour",
        "|colour",
        "unknown field `colour`",
    );
    assert!(!msg.contains("did you mean"), "{msg}");
}

#[test]
fn unknown_grasp_field_with_hint() {
    let text = grasp("seed = 1", "sed = 1");
    refused("g.toml", &text, "sed", "|sed", "did you mean `seed`");
}

#[test]
fn unknown_json_field_with_hint() {
    let text = edit(CONTACT_JSON, "\"h\": 0.5", "\"hh\": 0.5");
    let file = "p.json";
    let (stderr, _dir) = solve_refused(&[(file, &text)]);
    assert!(
        stderr.contains(":7:")
            && stderr.contains(": steps[1].hh: ")
            && stderr.contains("did you mean `h`"),
        "{stderr}"
    );
}

#[test]
fn direction_on_a_term_that_has_none() {
    let text = contact(
        "term = \"proximity\"",
        "term = \"proximity\"\ndirection = [0, 1]",
    );
    refused(
        "p.toml",
        &text,
        "cost[0].direction",
        "|[0, 1]",
        "does not apply",
    );
}

#[test]
fn motion_term_without_direction() {
    let text = contact("term = \"proximity\"", "term = \"motion\"");
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains(": cost[0].direction: ") && stderr.contains("needs a `direction`"),
        "{stderr}"
    );
}

// ---- indices and ranges ----------------------------------------------------------------------

#[test]
fn path_length_contact_index_out_of_range() {
    let text = contact(
        "term = \"proximity\"\nweight = 1.0",
        "term = \"path_length\"\ncontacts = [0, 2]",
    );
    refused(
        "p.toml",
        &text,
        "cost[0].contacts[1]",
        "[0, |2]",
        "out of range",
    );
}

#[test]
fn grasp_edge_index_out_of_range() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 4, jaw = 1 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[1].edge",
        "edge = |4",
        "from 0 to 3",
    );
}

#[test]
fn grasp_t_out_of_range() {
    let text = grasp("t = 0.5", "t = 1.5");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[0].t",
        "|1.5",
        "t in [0, 1]",
    );
}

#[test]
fn grasp_quality_t_out_of_range() {
    let text = edit(QUALITY, "{ edge = 1, t = 0.5", "{ edge = 1, t = -0.1");
    refused(
        "q.toml",
        &text,
        "objects[0].contacts[1].t",
        "|-0.1",
        "t in [0, 1]",
    );
}

#[test]
fn grasp_jaw_out_of_range() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 2, jaw = 2 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts[1].jaw",
        "jaw = |2",
        "from 0 to 1",
    );
}

#[test]
fn grasp_jaw_without_contacts() {
    let text = grasp("{ edge = 2, jaw = 1 }", "{ edge = 2, jaw = 0 }");
    refused(
        "g.toml",
        &text,
        "objects[0].contacts",
        "contacts = |[",
        "no contact is on jaw 1",
    );
}

#[test]
fn too_many_kept_solutions() {
    let text = grasp("keep = 2", "keep = 5");
    refused("g.toml", &text, "keep", "keep = |5", "from 1 to 4");
}

#[test]
fn zero_restarts() {
    let text = grasp("restarts = 4", "restarts = 0");
    refused(
        "g.toml",
        &text,
        "restarts",
        "restarts = |0",
        "from 1 to 100000",
    );
}

#[test]
fn zero_max_iterations() {
    let text = contact("max_iterations = 100", "max_iterations = 0");
    refused(
        "p.toml",
        &text,
        "solver.max_iterations",
        "max_iterations = |0",
        "from 1 to 1000000",
    );
}

#[test]
fn initial_guess_of_wrong_length() {
    let text = contact(
        "tolerance = 1e-6",
        "tolerance = 1e-6\ninitial_guess = [[0, 0, 0]]",
    );
    refused(
        "p.toml",
        &text,
        "solver.initial_guess",
        "|[[0, 0, 0]]",
        "N_t + 1 = 4",
    );
}

// ---- semantic checks of thesis Sec. 2.1.1 ----------------------------------------------------

#[test]
fn contact_point_off_the_boundary() {
    let text = contact("point = [0.0, 2.0]", "point = [0.1, 2.0]");
    refused(
        "p.toml",
        &text,
        "steps[2].contacts[1].point",
        "|[0.1, 2.0]",
        "away from the boundary",
    );
}

#[test]
fn tangent_not_along_the_edge() {
    let text = contact(
        "{ point = [0.0, 1.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 1.0], tangent = [1.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[1].contacts[1].tangent",
        "[0.0, 1.0], tangent = |[1.0, 1.0]",
        "not along the object's edge",
    );
}

#[test]
fn vertex_tangent_pointing_into_the_object() {
    let text = contact(
        "{ point = [0.0, 0.0], tangent = [0.0, 1.0] }",
        "{ point = [0.0, 0.0], tangent = [1.0, 1.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].contacts[1].tangent",
        "[0.0, 0.0], tangent = |[1.0, 1.0]",
        "points into the object",
    );
}

#[test]
fn contact_at_a_reflex_vertex() {
    // An L-shaped object: vertex [1, 1] is reflex, so no tangent is possible there.
    let text = contact(
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]]",
        "object = [[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [1.0, 1.0], [1.0, 3.0], [0.0, 3.0]]",
    );
    let text = edit(
        &text,
        "{ point = [3.0, 0.0], tangent = [-1.0, 0.0] }",
        "{ point = [1.0, 1.0], tangent = [-1.0, 0.0] }",
    );
    refused(
        "p.toml",
        &text,
        "steps[0].contacts[0].tangent",
        "[1.0, 1.0], tangent = |[-1.0, 0.0]",
        "into the object",
    );
}

#[test]
fn reduced_parameterization_with_too_many_contacts() {
    let text = contact(
        "dofs = [\"x\", \"y\", \"theta\"]",
        "dofs = [\"x\", \"theta\"]",
    );
    let text = edit(
        &text,
        "parameterization = \"auto\"",
        "parameterization = \"reduced\"",
    );
    refused(
        "p.toml",
        &text,
        "solver.parameterization",
        "|\"reduced\"",
        "N_c = 2 and N_d = 2",
    );
}

// ---- sizes -----------------------------------------------------------------------------------

/// A contact problem with `n` steps sharing one square object.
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
    let text = many_steps(10_001);
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains(": steps: ") && stderr.contains("more than the limit of 10000"),
        "{stderr}"
    );
}

#[test]
fn too_many_vertices_in_a_shorthand() {
    let text = contact(
        "polygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        "polygon = { regular = 10001, radius = 1.0 }",
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon.regular",
        "regular = |10001",
        "from 3 to 10000",
    );
}

#[test]
fn too_many_vertices_in_a_list() {
    let verts: Vec<String> = (0..10_001)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / 10_001.0;
            format!("[{}, {}]", 5.0 + a.cos(), a.sin())
        })
        .collect();
    let text = contact(
        "polygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]",
        &format!("polygon = [{}]", verts.join(", ")),
    );
    refused(
        "p.toml",
        &text,
        "obstacles[0].polygon",
        "polygon = |[[",
        "10001 vertices",
    );
}

#[test]
fn too_many_vertices_in_total() {
    // 5001 distinct 10-gons (one per step): 50 010 vertices, over the total of 50 000, while
    // each polygon is small and every step is valid.
    let mut s = String::from("kind = \"contact\"\n[effector]\ndofs = [\"theta\"]\n");
    for k in 0..5001 {
        let r = 1.0 + k as f64 * 1e-3;
        let (a, b) = (std::f64::consts::TAU / 10.0).sin_cos();
        let (px, py) = ((r + r * b) / 2.0, r * a / 2.0);
        s.push_str(&format!(
            "[[steps]]\nobject = {{ regular = 10, radius = {r:?} }}\npose = [0, 0, 0]\n\
             contacts = [ {{ point = [{px:?}, {py:?}], tangent = [{:?}, {:?}] }} ]\n",
            r * b - r,
            r * a
        ));
    }
    let stderr = solve_refused(&[("p.toml", &s)]).0;
    assert!(
        stderr.contains("steps[") && stderr.contains("max_total_vertices"),
        "{stderr}"
    );
}

#[test]
fn too_many_contacts_per_step() {
    let contacts = vec!["{ point = [3.0, 0.0], tangent = [-1.0, 0.0] }"; 65].join(", ");
    let text = contact(
        "contacts = [ { point = [3.0, 0.0], tangent = [-1.0, 0.0] }, { point = [0.0, 0.0], tangent = [0.0, 1.0] } ]",
        &format!("contacts = [{contacts}]"),
    );
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains(": steps[0].contacts: ")
            && stderr.contains("65 contacts, more than the limit of 64"),
        "{stderr}"
    );
}

#[test]
fn too_many_obstacles() {
    let one = "[[obstacles]]\npolygon = [[5.0, 0.0], [6.0, 0.0], [5.5, 1.0]]\n";
    let text = contact(one, &one.repeat(101));
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains(": obstacles: ") && stderr.contains("more than the limit of 100"),
        "{stderr}"
    );
}

#[test]
fn too_many_cost_terms() {
    let text = contact(
        "[[cost]]\nterm = \"proximity\"\nweight = 1.0\n",
        &"[[cost]]\nterm = \"constant\"\n".repeat(65),
    );
    let stderr = solve_refused(&[("p.toml", &text)]).0;
    assert!(
        stderr.contains(": cost: ") && stderr.contains("more than the limit of 64"),
        "{stderr}"
    );
}

#[test]
fn too_many_grasp_objects() {
    let obj = &GRASP[GRASP.find("[[objects]]").unwrap()..];
    let text = format!(
        "{}{}",
        &GRASP[..GRASP.find("[[objects]]").unwrap()],
        obj.repeat(101)
    );
    let stderr = solve_refused(&[("g.toml", &text)]).0;
    assert!(
        stderr.contains(": objects: ")
            && stderr.contains("101 objects, more than the limit of 100"),
        "{stderr}"
    );
}

#[test]
fn too_many_restarts() {
    let text = grasp("restarts = 4", "restarts = 100001");
    refused("g.toml", &text, "restarts", "|100001", "from 1 to 100000");
}

#[test]
fn too_many_iterations() {
    let text = contact("max_iterations = 100", "max_iterations = 1000001");
    refused(
        "p.toml",
        &text,
        "solver.max_iterations",
        "|1000001",
        "from 1 to 1000000",
    );
}

#[test]
fn file_larger_than_the_limit() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.toml");
    let f = std::fs::File::create(&path).unwrap();
    f.set_len(64 * 1024 * 1024 + 1).unwrap(); // sparse: no disk space used
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("huge.toml") && stderr.contains("more than the limit"),
        "{stderr}"
    );
    assert!(!out.exists());
}

// ---- files -----------------------------------------------------------------------------------

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(dir.path().join("nope.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("nope.toml") && stderr.contains("cannot read"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn unknown_extension() {
    let stderr = solve_refused(&[("p.txt", CONTACT)]).0;
    assert!(
        stderr.contains("p.txt") && stderr.contains("*.toml or *.json"),
        "{stderr}"
    );
}

#[test]
fn not_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(&path, b"kind = \"contact\"\nname = \"\xff\"\n").unwrap();
    let out = dir.path().join("out");
    let o = effopt()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("p.toml") && stderr.contains("not UTF-8"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn a_grasp_quality_file_is_not_solved() {
    let stderr = solve_refused(&[("q.toml", QUALITY)]).0;
    assert!(
        stderr.contains("q.toml") && stderr.contains("grasp-quality"),
        "{stderr}"
    );
}

// ---- batches ---------------------------------------------------------------------------------

#[test]
fn a_batch_whose_second_file_is_invalid_writes_nothing() {
    let bad = contact("h = 0.5", "h = -0.5");
    let stderr = solve_refused(&[("a.toml", CONTACT), ("b.toml", &bad)]).0;
    assert!(
        stderr.contains("b.toml:") && stderr.contains(": steps[1].h: "),
        "{stderr}"
    );
    assert!(!stderr.contains("a.toml"), "{stderr}");
}

#[test]
fn a_batch_with_an_invalid_grasp_file_writes_nothing() {
    let bad = grasp("t = 0.5", "t = 2.0");
    let stderr = solve_refused(&[("a.toml", CONTACT), ("g.toml", &bad)]).0;
    assert!(stderr.contains(": objects[0].contacts[0].t: "), "{stderr}");
}

#[test]
fn every_invalid_file_of_a_batch_is_reported() {
    let bad1 = contact("h = 0.5", "h = 0.0");
    let bad2 = grasp("seed = 1", "sed = 1");
    let stderr = solve_refused(&[("a.toml", &bad1), ("b.toml", CONTACT), ("c.toml", &bad2)]).0;
    assert!(
        stderr.contains("a.toml:") && stderr.contains("c.toml:"),
        "{stderr}"
    );
}

#[test]
fn an_invalid_file_leaves_an_existing_output_folder_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("solution.json"), "{\"status\": \"solved\"}\n").unwrap();
    let path = dir.path().join("p.toml");
    std::fs::write(&path, contact("h = 0.5", "h = nan")).unwrap();
    effopt()
        .arg("solve")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    assert_eq!(files_under(&out), vec![PathBuf::from("solution.json")]);
    assert_eq!(
        std::fs::read_to_string(out.join("solution.json")).unwrap(),
        "{\"status\": \"solved\"}\n"
    );
}
