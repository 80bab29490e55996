//! The motion shorthand of contact problems and contacts by edge or vertex: each form expands to
//! the same canonical steps as a hand-written file (golden tests), errors keep their field paths
//! and positions, and problems written by `write_problem` read back equal.

mod io_common;

use effopt::contact::{samples, ContactProblem};
use effopt::io::{load_problem, parse_str, write_problem, Format, Problem};
use io_common::*;
use std::path::Path;

const HEAD: &str = "kind = \"contact\"\n[effector]\ndofs = [\"x\", \"y\"]\n";

/// The example of the file contract's "Motion shorthand" section, exactly as written there.
const CONTRACT_EXAMPLE: &str = r#"[object]
polygon = { rectangle = [1.0, 0.6] }          # any polygon form; the object's own frame

[motion]
steps = 20                                     # N_t: poses k = 0..N_t
h = 1.0                                        # or a list of N_t values
keyframes = [ { step = 0, pose = [0.0, 0.3, 0.0] },
              { step = 20, pose = [0.5, 0.8, -1.5708] } ]
interpolation = "se2"                          # constant twist between keyframes; or "linear"

[[contacts]]                                   # fixed on the object at every step
edge = 3                                       # edge e runs from vertex e to vertex e+1
t = 0.75                                       # tangent: the edge's direction (vertex e -> e+1)
# sliding: t = { from = 0.2, to = 0.8 } (linear in k); or { vertex = i }; or point/tangent
"#;

/// The example's last angle, as written there (not exactly -pi/2).
#[allow(clippy::approx_constant)]
const CONTRACT_END_ANGLE: f64 = -1.5708;

fn load(text: &str) -> ContactProblem {
    match toml(text) {
        Ok(p) => contact(p),
        Err(e) => panic!("{e}\n{text}"),
    }
}

/// Equal problems, poses and contacts to 1e-12 (the shorthand computes what a file spells out).
fn assert_same(a: &ContactProblem, b: &ContactProblem) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.effector, b.effector);
    assert_eq!(a.obstacles, b.obstacles);
    assert_eq!(a.cost, b.cost);
    assert_eq!(a.solver, b.solver);
    assert_eq!(a.steps.len(), b.steps.len());
    for (k, (s, t)) in a.steps.iter().zip(&b.steps).enumerate() {
        assert_eq!(s.object, t.object, "step {k}");
        assert_eq!(s.h, t.h, "step {k}");
        let (p, q) = (s.pose.to_array(), t.pose.to_array());
        assert!(
            (0..3).all(|c| (p[c] - q[c]).abs() < 1e-12),
            "step {k}: {p:?} {q:?}"
        );
        assert_eq!(s.contacts.len(), t.contacts.len());
        for (i, (c, d)) in s.contacts.iter().zip(&t.contacts).enumerate() {
            assert!(
                (c.point_o - d.point_o).norm() < 1e-12,
                "step {k} contact {i}"
            );
            assert!(
                (c.tangent_o - d.tangent_o).norm() < 1e-12,
                "step {k} contact {i}"
            );
        }
    }
}

#[test]
fn the_contract_example_is_accepted_as_written() {
    let p = load(&format!("{HEAD}{CONTRACT_EXAMPLE}"));
    assert_eq!((p.num_intervals(), p.num_contacts()), (20, 1));
    assert_eq!(p.steps[0].pose.to_array(), [0.0, 0.3, 0.0]);
    assert_eq!(p.steps[20].pose.to_array(), [0.5, 0.8, CONTRACT_END_ANGLE]);
    assert!(p.steps.iter().all(|s| s.h == 1.0));
    // Edge 3 of the rectangle is its left side, from [-0.5, 0.3] down to [-0.5, -0.3].
    let c = p.steps[7].contacts[0];
    assert!((c.point_o - nalgebra::Point2::new(-0.5, -0.15)).norm() < 1e-15);
    assert_eq!(c.tangent_o, nalgebra::Vector2::new(0.0, -1.0));
    // A constant twist: one point of the object stays where it is in the world (the fixed
    // point of the motion from T0 to T1), and the angle grows linearly.
    let (t0, t1) = (p.steps[0].pose, p.steps[20].pose);
    let r = |a: f64| nalgebra::Matrix2::new(a.cos(), -a.sin(), a.sin(), a.cos());
    // Solve c = R(phi) (c - p0) + p1 for the world fixed point c of T1 T0^{-1}.
    let a = nalgebra::Matrix2::identity() - r(t1.theta - t0.theta);
    let c =
        a.try_inverse().unwrap() * (t1.translation() - r(t1.theta - t0.theta) * t0.translation());
    let local = t0.inverse_transform_point(&c.into());
    for (k, s) in p.steps.iter().enumerate() {
        let w = s.pose.transform_point(&local);
        assert!((w.coords - c).norm() < 1e-12, "step {k}: {w} vs {c}");
        assert!((s.pose.theta - (CONTRACT_END_ANGLE * k as f64 / 20.0)).abs() < 1e-12);
    }
}

/// A 1 x 0.6 box turned a quarter turn clockwise about its bottom-right corner [0.5, 0] in
/// four steps, with one contact of each form.
const BOX_CONTACTS: &str = r#"
[[contacts]]
edge = 3
t = 0.25
[[contacts]]
edge = 3
t = 0.25
reverse = true
[[contacts]]
edge = 0
t = { from = 0.0, to = 1.0 }
[[contacts]]
vertex = 2
[[contacts]]
vertex = 1
tangent = [1.0, 1.0]
[[contacts]]
point = [0.1, 0.3]
tangent = [-2.0, 0.0]
"#;

fn box_steps_by_hand() -> String {
    let poses = [
        "[0.0, 0.3, 0.0]",
        "[0.15286526345388357, 0.4685055759359309, -0.39269908169872414]",
        "[0.35857864376269044, 0.565685424949238, -0.7853981633974483]",
        "[0.5858221435708411, 0.5767447959651704, -1.1780972450961724]",
        "[0.7999999999999999, 0.5, -1.5707963267948966]",
    ];
    let slide = ["-0.5", "-0.25", "0.0", "0.25", "0.5"];
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let mut text =
        format!("{HEAD}[[steps]]\nobject = [[-0.5, -0.3], [0.5, -0.3], [0.5, 0.3], [-0.5, 0.3]]\n");
    for k in 0..5 {
        if k > 0 {
            text += "[[steps]]\n";
        }
        text += &format!(
            "pose = {}\nh = 0.5\ncontacts = [\n\
             {{ point = [-0.5, 0.15], tangent = [0.0, -1.0] }},\n\
             {{ point = [-0.5, 0.15], tangent = [0.0, 1.0] }},\n\
             {{ point = [{}, -0.3], tangent = [1.0, 0.0] }},\n\
             {{ point = [0.5, 0.3], tangent = [-{s:?}, {s:?}] }},\n\
             {{ point = [0.5, -0.3], tangent = [{s:?}, {s:?}] }},\n\
             {{ point = [0.1, 0.3], tangent = [-1.0, 0.0] }} ]\n",
            poses[k], slide[k]
        );
    }
    text
}

#[test]
fn rotate_keyframes_and_a_hand_written_file_agree() {
    let by_hand = load(&box_steps_by_hand());
    let object = "[object]\npolygon = { rectangle = [1.0, 0.6] }\n";
    let rotate = load(&format!(
        "{HEAD}{object}[motion]\nsteps = 4\nh = 0.5\nstart = [0.0, 0.3, 0.0]\n\
         rotate = {{ pivot = [0.5, 0.0], angle = -1.5707963267948966 }}\n{BOX_CONTACTS}"
    ));
    assert_same(&rotate, &by_hand);
    let twist = load(&format!(
        "{HEAD}{object}[motion]\nsteps = 4\nh = [0.5, 0.5, 0.5, 0.5]\n\
         keyframes = [{{ step = 0, pose = [0.0, 0.3, 0.0] }}, \
         {{ step = 4, pose = [0.8, 0.5, -1.5707963267948966] }}]\n{BOX_CONTACTS}"
    ));
    assert_same(&twist, &by_hand);
    // The expanded problem shares one object polygon, as a file that leaves it out.
    assert!(rotate
        .steps
        .iter()
        .all(|s| std::sync::Arc::ptr_eq(&s.object, &rotate.steps[0].object)));
}

#[test]
fn linear_keyframes_and_a_list_of_time_steps() {
    let short = load(&format!(
        "{HEAD}[object]\npolygon = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\n\
         [motion]\nsteps = 4\nh = [0.5, 0.25, 1.0, 2.0]\ninterpolation = \"linear\"\n\
         keyframes = [{{ step = 0, pose = [0.0, 0.0, 0.0] }}, {{ step = 2, pose = [1.0, 2.0, 1.0] }},\n\
         {{ step = 4, pose = [1.0, 0.0, -1.0] }}]\n\
         [[contacts]]\nvertex = 0\n"
    ));
    let mut by_hand = format!("{HEAD}[[steps]]\nobject = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]\n");
    let poses = [
        "[0.0, 0.0, 0.0]",
        "[0.5, 1.0, 0.5]",
        "[1.0, 2.0, 1.0]",
        "[1.0, 1.0, 0.0]",
        "[1.0, 0.0, -1.0]",
    ];
    let hs = [0.5, 0.5, 0.25, 1.0, 2.0];
    let s = std::f64::consts::FRAC_1_SQRT_2;
    for k in 0..5 {
        if k > 0 {
            by_hand += "[[steps]]\n";
        }
        // Vertex 0's default tangent: the mean of [0, -1] (from vertex 2) and [1, 0] (to vertex 1).
        by_hand += &format!(
            "pose = {}\nh = {:?}\ncontacts = [{{ point = [0.0, 0.0], tangent = [{s:?}, -{s:?}] }}]\n",
            poses[k], hs[k]
        );
    }
    assert_same(&short, &load(&by_hand));
}

#[test]
fn a_straight_translation_is_the_same_in_both_interpolations() {
    let text = |interp: &str| {
        format!(
            "{HEAD}[object]\npolygon = {{ regular = 5, radius = 1.0 }}\n[motion]\nsteps = 5\n\
             keyframes = [{{ step = 0, pose = [0.0, 0.0, 0.4] }}, {{ step = 5, pose = [2.0, -1.0, 0.4] }}]\n\
             interpolation = \"{interp}\"\n[[contacts]]\nedge = 1\nt = 0.5\n"
        )
    };
    assert_same(&load(&text("se2")), &load(&text("linear")));
}

#[test]
fn canonical_steps_take_contacts_by_edge_and_vertex() {
    let by_point = CONTACT_TOML;
    // CONTACT_TOML's unit square: [0, 0.5] is the middle of edge 3 (from [0, 1] to [0, 0]), its
    // tangent [0, 2] (normalized) the reverse of that edge's direction.
    let by_edge = edit(
        CONTACT_TOML,
        "{ point = [0.0, 0.5], tangent = [0.0, 2.0] }",
        "{ edge = 3, t = 0.5, reverse = true }",
    );
    assert_eq!(toml(&by_edge).unwrap(), toml(by_point).unwrap());
    let at_vertex = edit(
        CONTACT_TOML,
        "{ point = [0.0, 0.5], tangent = [0.0, 2.0] }",
        "{ vertex = 3, tangent = [0.0, 1.0] }",
    );
    let p = contact(toml(&at_vertex).unwrap());
    assert_eq!(
        p.steps[0].contacts[0].point_o,
        nalgebra::Point2::new(0.0, 1.0)
    );
}

#[test]
fn a_point_off_the_boundary_is_refused_with_a_fix_to_copy() {
    // A 24-gon disk: a point typed to four decimals misses the boundary.
    let text = format!(
        "{HEAD}[[steps]]\nobject = {{ regular = 24, radius = 1.0 }}\npose = [0.0, 0.0, 0.0]\n\
         contacts = [{{ point = [0.9160, 0.3794], tangent = [-0.3827, 0.9239] }}]\n\
         [[steps]]\npose = [0.0, 0.1, 0.0]\n\
         contacts = [{{ point = [0.9160, 0.3794], tangent = [-0.3827, 0.9239] }}]\n"
    );
    let msg = bad_toml(
        &text,
        "steps[0].contacts[0].point",
        Some("[0.9160, 0.3794], tangent = [-0.3827, 0.9239] }]\n[[steps]]\npose = [0.0, 0.1"),
        "away from the boundary",
    );
    assert!(msg.contains("on edge 1 at t = "), "{msg}");
    // The suggested contact, copied into the file, is accepted.
    let fix = msg
        .split("e.g. the contact ")
        .nth(1)
        .and_then(|r| r.split(" (its tangent").next())
        .unwrap_or_else(|| panic!("{msg}"));
    assert!(
        fix.starts_with("{ edge = 1, t = 0.") && !fix.contains("reverse"),
        "{fix}"
    );
    let fixed = text.replace(
        "{ point = [0.9160, 0.3794], tangent = [-0.3827, 0.9239] }",
        fix,
    );
    let p = contact(toml(&fixed).unwrap());
    assert!((p.steps[1].contacts[0].point_o - nalgebra::Point2::new(0.9160, 0.3794)).norm() < 1e-4);
}

#[test]
fn shorthand_errors_name_the_field_written() {
    let ex = format!("{HEAD}{CONTRACT_EXAMPLE}");
    // Mixing the shorthand with [[steps]] says which to keep.
    let mixed = format!("{ex}[[steps]]\npose = [0.0, 0.0, 0.0]\ncontacts = []\n");
    let msg = bad_toml(
        &mixed,
        "object",
        Some("[object]"),
        "both `[[steps]]` and the motion shorthand",
    );
    assert!(msg.contains("keep `[[steps]]` and remove"), "{msg}");
    // Keyframes must cover steps 0 and N_t, in increasing order.
    let t = edit(&ex, "{ step = 20, pose", "{ step = 19, pose");
    bad_toml(
        &t,
        "motion.keyframes[1].step",
        Some("19, pose"),
        "last keyframe is at step 19",
    );
    let t = edit(&ex, "{ step = 0, pose", "{ step = 1, pose");
    bad_toml(
        &t,
        "motion.keyframes[0].step",
        Some("1, pose"),
        "first keyframe is at step 1",
    );
    let t = edit(
        &ex,
        "pose = [0.0, 0.3, 0.0] },",
        "pose = [0.0, 0.3, 0.0] }, { step = 0, pose = [0.0, 0.0, 0.0] },",
    );
    bad_toml(
        &t,
        "motion.keyframes[1].step",
        None,
        "not after keyframe 0's step 0",
    );
    // Time steps: one per interval, each positive.
    let t = edit(&ex, "h = 1.0 ", "h = [1.0, 2.0] ");
    bad_toml(
        &t,
        "motion.h",
        Some("[1.0, 2.0]"),
        "2 time steps given for N_t = 20",
    );
    let list = (0..20)
        .map(|i| if i == 6 { "-1.0" } else { "0.5" })
        .collect::<Vec<_>>()
        .join(", ");
    let t = edit(&ex, "h = 1.0 ", &format!("h = [{list}] "));
    bad_toml(&t, "motion.h[6]", Some("-1.0"), "time step h is -1");
    let t = edit(&ex, "\"se2\"", "\"se3\"");
    bad_toml(
        &t,
        "motion.interpolation",
        Some("\"se3\""),
        "did you mean `se2`",
    );
    let t = edit(&ex, "t = 0.75 ", "t = { from = 0.2, to = 1.5 } ");
    bad_toml(&t, "contacts[0].t.to", Some("1.5 }"), "outside the edge");
    let t = edit(&ex, "edge = 3 ", "edge = 4 ");
    bad_toml(
        &t,
        "contacts[0].edge",
        Some("4 "),
        "edge index 4 is out of range",
    );
    let t = edit(&ex, "-1.5708", "6.283185307179586");
    bad_toml(
        &t,
        "motion.keyframes[1].pose",
        Some("[0.5, 0.8"),
        "whole turns",
    );
    let t = ex.replace("[[contacts]]", "[[contcts]]");
    bad_toml(&t, "contcts", None, "unknown field `contcts`");
    let cut = ex.find("[[contacts]]").unwrap();
    bad_toml(
        &ex[..cut],
        "contacts",
        None,
        "shorthand's `contacts` is missing",
    );
    let t = edit(
        &ex,
        "keyframes = [",
        "rotate = { pivot = [0.0, 0.0], angle = 1.0 }\nkeyframes = [",
    );
    bad_toml(
        &t,
        "motion.rotate",
        Some("{ pivot"),
        "both `keyframes` and `rotate`",
    );
    // A vertex contact at a reflex corner has no tangent: reported at the contact as written,
    // with the step.
    let l = format!(
        "{HEAD}[object]\npolygon = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 2.0], [0.0, 2.0]]\n\
         [motion]\nsteps = 2\nrotate = {{ pivot = [0.0, 0.0], angle = 0.5 }}\n[[contacts]]\nvertex = 3\n"
    );
    bad_toml(
        &l,
        "contacts[0].vertex",
        Some("3\n"),
        "points into the object",
    );
}

#[test]
fn the_shorthand_reads_the_same_in_json() {
    let toml_text = format!(
        "{HEAD}[object]\npolygon = {{ regular = 6, radius = 1 }}\n[motion]\nsteps = 3\nh = [1, 0.5, 2]\n\
         keyframes = [{{ step = 0, pose = [0, 0, 0] }}, {{ step = 3, pose = [1, 0, 1] }}]\n\
         [[contacts]]\nedge = 2\nt = {{ from = 0, to = 1 }}\n[[contacts]]\nvertex = 4\nreverse = true\n"
    );
    let json_text = r#"{"kind": "contact", "effector": {"dofs": ["x", "y"]},
        "object": {"polygon": {"regular": 6, "radius": 1}},
        "motion": {"steps": 3, "h": [1, 0.5, 2],
                   "keyframes": [{"step": 0, "pose": [0, 0, 0]}, {"step": 3, "pose": [1, 0, 1]}]},
        "contacts": [{"edge": 2, "t": {"from": 0, "to": 1}}, {"vertex": 4, "reverse": true}]}"#;
    assert_eq!(toml(&toml_text).unwrap(), json(json_text).unwrap());
    let bad = json_text.replace("\"to\": 1", "\"to\": 2");
    bad_json(&bad, "contacts[0].t.to", Some("2}}"), "outside the edge");
}

#[test]
fn neither_steps_nor_shorthand_is_refused() {
    bad_toml(HEAD, "steps", None, "required field `steps` is missing");
}

#[test]
fn written_problems_read_back_equal() {
    // The cam's tangents are exact unit vectors: the problem reads back exactly equal.
    let cam = Problem::Contact(samples::cam(10));
    for format in [Format::Toml, Format::Json] {
        let text = write_problem(&cam, format).unwrap();
        assert_eq!(
            parse_str(&text, format, Path::new("w")).unwrap(),
            cam,
            "{text}"
        );
    }
    // Tangents computed in code may move by a unit in the last place when normalized on read;
    // everything else reads back exactly.
    for p in [
        samples::square_slide(8),
        samples::scoop_slide(8),
        samples::pickup(6),
    ] {
        for format in [Format::Toml, Format::Json] {
            let text = write_problem(&Problem::Contact(p.clone()), format).unwrap();
            let back = contact(parse_str(&text, format, Path::new("w")).unwrap());
            assert_same(&back, &p);
            for (s, t) in back.steps.iter().zip(&p.steps) {
                assert_eq!(s.pose, t.pose);
                for (c, d) in s.contacts.iter().zip(&t.contacts) {
                    assert_eq!(c.point_o, d.point_o);
                    assert!((c.tangent_o - d.tangent_o).norm() <= 4.0 * f64::EPSILON);
                }
            }
        }
    }
}

#[test]
fn every_example_file_reads_back_equal_after_writing() {
    let mut n = 0;
    for entry in std::fs::read_dir("problems").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let p = load_problem(&path).unwrap_or_else(|e| panic!("{e}"));
        for format in [Format::Toml, Format::Json] {
            let text = write_problem(&p, format).unwrap();
            let back = parse_str(&text, format, &path).unwrap_or_else(|e| panic!("{e}\n{text}"));
            assert_eq!(back, p, "{}", path.display());
        }
        n += 1;
    }
    assert!(n >= 10, "{n} example files");
}

#[test]
fn the_box_tipping_file_is_short_and_turns_about_its_corner() {
    let text = std::fs::read_to_string("problems/box-tipping.toml").unwrap();
    assert!(text.lines().count() < 40);
    let p = contact(load_problem("problems/box-tipping.toml").unwrap());
    assert_eq!((p.num_intervals(), p.num_contacts()), (20, 1));
    // The bottom-right corner stays on the table, at the pivot.
    let corner = nalgebra::Point2::new(1.0, 0.0);
    for s in &p.steps {
        assert!((s.pose.transform_point(&corner) - corner).norm() < 1e-12);
    }
    let end = p.steps[20].pose.to_array();
    assert!((end[0] - 1.0).abs() < 1e-12 && (end[1] - 1.0).abs() < 1e-12);
    assert!((end[2] + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Any two keyframes whose angles differ by less than a turn: the expansion starts and ends
    /// at them exactly, turns linearly, keeps the motion's fixed point still (a constant
    /// twist), and reads back the same after writing.
    #[test]
    fn se2_keyframes_are_a_constant_twist(
        x0 in -3.0..3.0f64, y0 in -3.0..3.0f64, a0 in -4.0..4.0f64,
        x1 in -3.0..3.0f64, y1 in -3.0..3.0f64, turn in 0.05..6.0f64, negative: bool,
        n_t in 1usize..25,
    ) {
        let a1 = if negative { a0 - turn } else { a0 + turn };
        let text = format!(
            "{HEAD}[object]\npolygon = {{ regular = 7, radius = 0.5 }}\n[motion]\nsteps = {n_t}\n\
             keyframes = [{{ step = 0, pose = [{x0:?}, {y0:?}, {a0:?}] }}, \
             {{ step = {n_t}, pose = [{x1:?}, {y1:?}, {a1:?}] }}]\n\
             [[contacts]]\nedge = 2\nt = {{ from = 0.1, to = 0.9 }}\n"
        );
        let p = load(&text);
        proptest::prop_assert_eq!(p.steps[0].pose.to_array(), [x0, y0, a0]);
        proptest::prop_assert_eq!(p.steps[n_t].pose.to_array(), [x1, y1, a1]);
        let (t0, t1) = (p.steps[0].pose, p.steps[n_t].pose);
        let phi = a1 - a0;
        let r = nalgebra::Matrix2::new(phi.cos(), -phi.sin(), phi.sin(), phi.cos());
        let c = (nalgebra::Matrix2::identity() - r).try_inverse().unwrap()
            * (t1.translation() - r * t0.translation());
        let local = t0.inverse_transform_point(&c.into());
        for (k, s) in p.steps.iter().enumerate() {
            let w = s.pose.transform_point(&local);
            proptest::prop_assert!((w.coords - c).norm() < 1e-9 * (1.0 + c.norm()), "step {}", k);
            let theta = a0 + phi * k as f64 / n_t as f64;
            proptest::prop_assert!((s.pose.theta - theta).abs() < 1e-12);
        }
        let written = write_problem(&Problem::Contact(p.clone()), Format::Toml).unwrap();
        assert_same(&contact(toml(&written).unwrap()), &p);
    }
}
