//! Valid canonical problem texts shared by the io tests.
#![allow(dead_code)]

use effopt::io::{parse_str, Format, LoadError, Location, Problem};
use std::path::Path;

pub const CONTACT_TOML: &str = r#"kind = "contact"
name = "square slide"

[effector]
dofs = ["x", "theta"]
start = [0.0, 0.0, 0.0]
fix_start = true
max_speed = 1.0
max_turn_rate = 0.5

[[steps]]
object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { point = [0.0, 0.5], tangent = [0.0, 2.0] } ]

[[steps]]
pose = [0.0, 0.1, 0.0]
h = 0.5
contacts = [ { point = [0.0, 0.6], tangent = [0.0, 1.0] } ]

[[steps]]
object = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
pose = [0.0, 0.2, 0.0]
contacts = [ { point = [0.0, 0.0], tangent = [1.0, -1.0] } ]

[[obstacles]]
polygon = [[3.0, 0.0], [4.0, 0.0], [3.5, 1.0]]

[[cost]]
term = "proximity"

[[cost]]
term = "motion"
direction = [0, 2]
weight = 0.5

[[cost]]
term = "path_length"
contacts = [0]

[[cost]]
term = "constant"

[solver]
parameterization = "reduced"
max_iterations = 100
tolerance = 1e-6
initial_guess = [[0, 0, 0], [0, 0, 0.1], [0, 0, 0.2]]
"#;

pub const CONTACT_JSON: &str = r#"{
  "kind": "contact",
  "name": "square slide",
  "effector": {"dofs": ["x", "theta"], "start": [0, 0, 0], "fix_start": true,
               "max_speed": 1.0, "max_turn_rate": 0.5},
  "steps": [
    {"object": [[0, 0], [1, 0], [1, 1], [0, 1]], "pose": [0, 0, 0],
     "contacts": [{"point": [0, 0.5], "tangent": [0, 2]}]},
    {"pose": [0, 0.1, 0], "h": 0.5,
     "contacts": [{"point": [0, 0.6], "tangent": [0, 1]}]},
    {"object": [[0, 0], [1, 0], [1, 1], [0, 1]], "pose": [0, 0.2, 0],
     "contacts": [{"point": [0, 0], "tangent": [1, -1]}]}
  ],
  "obstacles": [{"polygon": [[3, 0], [4, 0], [3.5, 1]]}],
  "cost": [
    {"term": "proximity"},
    {"term": "motion", "direction": [0, 2], "weight": 0.5},
    {"term": "path_length", "contacts": [0]},
    {"term": "constant"}
  ],
  "solver": {"parameterization": "reduced", "max_iterations": 100, "tolerance": 1e-6,
             "initial_guess": [[0, 0, 0], [0, 0, 0.1], [0, 0, 0.2]]}
}
"#;

pub const QUALITY_TOML: &str = r#"kind = "grasp-quality"
friction = 0.3
preload = 1.0
wrench = [0.0, 0.0, 0.0]
free_preload = false

[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
theta = 0.0
contacts = [ { edge = 3, t = 0.5, jaw = 0 }, { edge = 1, t = 0.5, jaw = 1 } ]
"#;

pub const QUALITY_JSON: &str = r#"{"kind": "grasp-quality", "friction": 0.3, "preload": 1.0,
 "wrench": [0, 0, 0], "free_preload": false,
 "objects": [{"polygon": [[-1, -1], [1, -1], [1, 1], [-1, 1]], "theta": 0,
              "contacts": [{"edge": 3, "t": 0.5, "jaw": 0}, {"edge": 1, "t": 0.5, "jaw": 1}]}]}
"#;

pub const GRASP_TOML: &str = r#"kind = "grasp"
friction = 0.3
preload = 1.0
torque_robust = false
wrench = [0.0, 0.0, 0.0]
cost = "compact"
cost_weight = 1.0
restarts = 20
keep = 5
seed = 1

[[objects]]
polygon = [[0.0, 0.0], [0.0, 2.0], [2.0, 2.0], [2.0, 0.0]]
pose = [0.0, 0.0, 0.0]
contacts = [ { edge = 0, jaw = 0, t = 0.5 }, { edge = 2, jaw = 1 } ]

[[objects]]
polygon = [[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]]
pose = [5.0, 0.0, 0.5]
contacts = [ { edge = 2, jaw = 0 }, { edge = 1, jaw = 1, t = 0.25 } ]
"#;

pub const GRASP_JSON: &str = r#"{"kind": "grasp", "friction": 0.3, "preload": 1, "torque_robust": false,
 "wrench": [0, 0, 0], "cost": "compact", "cost_weight": 1, "restarts": 20, "keep": 5, "seed": 1,
 "objects": [
   {"polygon": [[0, 0], [0, 2], [2, 2], [2, 0]], "pose": [0, 0, 0],
    "contacts": [{"edge": 0, "jaw": 0, "t": 0.5}, {"edge": 2, "jaw": 1}]},
   {"polygon": [[0, 0], [3, 0], [0, 3]], "pose": [5, 0, 0.5],
    "contacts": [{"edge": 2, "jaw": 0}, {"edge": 1, "jaw": 1, "t": 0.25}]}
 ]}
"#;

pub fn toml(text: &str) -> Result<Problem, LoadError> {
    parse_str(text, Format::Toml, Path::new("p.toml"))
}

pub fn json(text: &str) -> Result<Problem, LoadError> {
    parse_str(text, Format::Json, Path::new("p.json"))
}

/// The location of `needle` in `text`; the needle must occur exactly once (without its `|`);
/// a `|` in it marks the position meant (default: the needle's start).
pub fn loc(text: &str, needle: &str) -> Location {
    let mark = needle.find('|').unwrap_or(0);
    let plain = needle.replacen('|', "", 1);
    let i = text
        .find(&plain)
        .unwrap_or_else(|| panic!("{plain:?} not in text"));
    assert_eq!(text.matches(&plain).count(), 1, "{plain:?} is not unique");
    Location::from_offset(text, i + mark)
}

/// `text` with `from` (which must occur exactly once) replaced by `to`.
pub fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "{from:?} is not unique");
    text.replacen(from, to, 1)
}

/// Asserts a TOML text fails on `field`, located at `at` (the first, unique occurrence of that
/// text), with `words` in the message; returns the message.
pub fn bad_toml(text: &str, field: &str, at: Option<&str>, words: &str) -> String {
    let e = toml(text).expect_err("the text must be refused");
    check(&e, text, field, at, words);
    e.to_string()
}

pub fn bad_json(text: &str, field: &str, at: Option<&str>, words: &str) -> String {
    let e = json(text).expect_err("the text must be refused");
    check(&e, text, field, at, words);
    e.to_string()
}

pub fn check(e: &LoadError, text: &str, field: &str, at: Option<&str>, words: &str) {
    let msg = e.to_string();
    assert!(matches!(e, LoadError::Invalid { .. }), "{msg}");
    assert_eq!(e.field().unwrap().to_string(), field, "{msg}");
    assert!(msg.contains(&format!(": {field}: ")), "{msg}");
    assert!(msg.contains(words), "{msg:?} lacks {words:?}");
    let l = e.location().expect("a location");
    if let Some(at) = at {
        assert_eq!(l, loc(text, at), "{msg}");
    }
    assert!(msg.starts_with(&format!("{}:{}:{}: ", e.file().display(), l.line, l.column)));
}

pub fn contact(p: Problem) -> effopt::contact::ContactProblem {
    match p {
        Problem::Contact(c) => c,
        other => panic!("not a contact problem: {other:?}"),
    }
}
