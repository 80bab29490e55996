//! The edge margin of `[robustness] margin = f`: a problem whose optimum puts every contact at
//! an edge end (a square held on two opposite faces with no `J_P`: the contacts spread to the
//! corners) ends with every `t` in `[f, 1 - f]`, `solved` and verified; the verifier refuses
//! the unconstrained design under the margin; the loader refuses a margin outside `[0, 0.5)`
//! with the field's line and column.

use std::path::Path;

use effopt::grasp::config::ObjectGrasp;
use effopt::grasp::design::{design, DesignSettings, Sequential};
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::solution::GripperSolution;
use effopt::grasp::verify::verify_grasp;
use effopt::io::{parse_str, Format, LoadError, Location, Problem};
use effopt::nlp::Status;

/// A 2 x 2 square, two contacts of jaw 0 on its left face (edge 3), two of jaw 1 on its right
/// face (edge 1), no `J_P`; `section` is appended (a `[robustness]` table or nothing).
fn square_text(section: &str) -> String {
    format!(
        r#"kind = "grasp"
friction = 0.3
preload = 1.0
torque_robust = false
wrench = [0.0, 0.0, 0.0]
cost = "none"
restarts = 2
keep = 1
seed = 1

[[objects]]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
pose = [0.0, 0.0, 0.0]
contacts = [{{ edge = 3, jaw = 0, t = 0.4 }}, {{ edge = 3, jaw = 0, t = 0.6 }}, {{ edge = 1, jaw = 1, t = 0.4 }}, {{ edge = 1, jaw = 1, t = 0.6 }}]
{section}"#
    )
}

fn parse(text: &str) -> Result<GraspProblem, LoadError> {
    match parse_str(text, Format::Toml, Path::new("square.toml"))? {
        Problem::Grasp(p) => Ok(p),
        other => panic!("not a grasp problem: {other:?}"),
    }
}

fn best(problem: &GraspProblem) -> GripperSolution {
    let result = design(problem, &DesignSettings::new(), &mut Sequential, None).unwrap();
    result.solution.solutions.into_iter().next().unwrap()
}

/// The written jaws as the verifier takes them (vertex arrays).
fn jaw_arrays(s: &GripperSolution) -> Option<[Vec<[f64; 2]>; 2]> {
    s.jaws
        .as_ref()
        .map(|j| j.clone().map(|v| v.iter().map(|p| [p.x, p.y]).collect()))
}

fn grasps(s: &GripperSolution) -> Vec<ObjectGrasp> {
    s.grasps
        .iter()
        .map(|g| ObjectGrasp {
            effector: g.effector,
            opening: g.opening,
            t: g.t.clone(),
        })
        .collect()
}

#[test]
fn contacts_pushed_to_the_corners_stay_within_the_margin() {
    let free = parse(&square_text("")).unwrap();
    assert_eq!(free.margin, 0.0);
    let free_best = best(&free);
    assert_eq!(free_best.status, Status::Solved);
    let t_free = &free_best.grasps[0].t;
    // Without a margin the optimum spreads each jaw's contacts to the face's two corners.
    assert!(
        t_free.iter().all(|&t| !(1e-6..=1.0 - 1e-6).contains(&t)),
        "the unconstrained optimum sits at the corners: {t_free:?}"
    );

    let f = 0.2;
    let margined = parse(&square_text(&format!("[robustness]\nmargin = {f}\n"))).unwrap();
    assert_eq!(margined.margin, f);
    assert_eq!(margined.objects.len(), 1, "a margin alone makes no copies");
    let m_best = best(&margined);
    assert_eq!(m_best.status, Status::Solved, "{m_best:?}");
    let t = &m_best.grasps[0].t;
    assert!(
        t.iter().all(|&t| (f..=1.0 - f).contains(&t)),
        "every t within [f, 1 - f]: {t:?}"
    );
    // The margin is active: the contacts go as far apart as it allows.
    assert!(
        t.iter()
            .all(|&t| (t - f).abs() < 1e-6 || (t - (1.0 - f)).abs() < 1e-6),
        "the contacts sit on the margin's bounds: {t:?}"
    );
    // Spreading the contacts less costs quality (a higher J_G).
    assert!(
        m_best.cost > free_best.cost,
        "{} vs {}",
        m_best.cost,
        free_best.cost
    );

    // The verifier checks the margin on the written design.
    let jaws = jaw_arrays(&m_best);
    let ok = verify_grasp(&margined, &grasps(&m_best), jaws.as_ref(), 1e-6);
    assert!(ok.passed, "{ok:?}");
    let corner = verify_grasp(
        &margined,
        &grasps(&free_best),
        jaw_arrays(&free_best).as_ref(),
        1e-6,
    );
    let edge = corner.edge_positions.as_ref().unwrap();
    assert!(!corner.passed && !edge.passed, "{corner:?}");
    assert!((edge.violation - f).abs() < 1e-6, "{edge:?}");
    // ... and the same corner design passes without it.
    let plain = verify_grasp(
        &free,
        &grasps(&free_best),
        jaw_arrays(&free_best).as_ref(),
        1e-6,
    );
    assert!(plain.passed, "{plain:?}");
}

#[test]
fn a_margin_outside_zero_to_one_half_is_refused_at_its_line_and_column() {
    for bad in ["0.5", "-0.1", "0.7", "nan"] {
        let text = square_text(&format!("[robustness]\nmargin = {bad}\n"));
        let e = parse(&text).unwrap_err();
        assert_eq!(
            e.field().map(ToString::to_string).as_deref(),
            Some("robustness.margin"),
            "{e}"
        );
        let line = text.lines().count();
        assert_eq!(e.location(), Some(Location { line, column: 10 }), "{e}");
        // (TOML's nan is refused as every non-finite number is, before the margin's check.)
        let msg = e.to_string();
        assert!(
            bad == "nan" || (msg.contains("edge margin") && msg.contains("0 <= f < 0.5")),
            "{msg}"
        );
    }
}

#[test]
fn a_margin_combines_with_variations_and_round_trips() {
    let text = square_text("[robustness]\nvariations = 2\nshape = 0.01\nmargin = 0.1\n");
    let p = parse(&text).unwrap();
    assert_eq!((p.objects.len(), p.margin), (3, 0.1));
    // The written problem (copies among its objects) keeps the margin, and makes no further
    // copies when read back.
    let written = toml::to_string(&p).unwrap();
    let back = parse(&written).unwrap();
    assert_eq!(back, p);
    // A section without `variations` makes no copies (`variations = 0` is refused:
    // tests/grasp_robustness.rs).
    let none = parse(&square_text("[robustness]\nshape = 0.02\n")).unwrap();
    assert_eq!((none.objects.len(), none.margin), (1, 0.0));
}

#[test]
fn auto_contacts_keep_the_margin() {
    let f = 0.4;
    let text = square_text(&format!("[robustness]\nmargin = {f}\n")).replace(
        "contacts = [{ edge = 3, jaw = 0, t = 0.4 }, { edge = 3, jaw = 0, t = 0.6 }, { edge = 1, jaw = 1, t = 0.4 }, { edge = 1, jaw = 1, t = 0.6 }]",
        "contacts = { auto = [2, 2] }",
    );
    let p = parse(&text).unwrap();
    assert!(p.objects[0].auto.is_some());
    let s = best(&p);
    assert!(s.status.is_usable(), "{s:?}");
    let t = &s.grasps[0].t;
    assert_eq!(t.len(), 4);
    assert!(
        t.iter().all(|&t| (f..=1.0 - f).contains(&t)),
        "every t within [f, 1 - f]: {t:?}"
    );
}
