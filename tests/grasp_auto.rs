//! Contacts chosen by the program (`contacts = "auto"`, docs/auto-contacts.md): the file
//! forms, the candidates and the designs of simple shapes, the same result across worker
//! processes and shards, and a file without any stable grasp.

use std::collections::BTreeSet;
use std::path::Path;

use assert_cmd::Command;
use effopt::grasp::auto::{self, AutoSettings};
use effopt::grasp::multistart::{self, MultistartSettings, RunOutcome};
use effopt::grasp::problem::GraspProblem;
use effopt::grasp::scale::Scale;
use effopt::io::{parse_str, write_problem, Format, Problem};
use serde_json::Value;

fn effopt() -> Command {
    Command::cargo_bin("effopt").unwrap()
}

/// A one-object design file around `polygon` with `contacts`.
fn one_object(polygon: &str, contacts: &str, restarts: usize) -> String {
    format!(
        "kind = \"grasp\"\nfriction = 0.3\nrestarts = {restarts}\nkeep = 2\nseed = 3\n\
         [[objects]]\npolygon = {polygon}\npose = [0.0, 0.0, 0.0]\ncontacts = {contacts}\n"
    )
}

fn parse(text: &str) -> GraspProblem {
    match parse_str(text, Format::Toml, "t.toml".as_ref()) {
        Ok(Problem::Grasp(p)) => p,
        other => panic!("{other:?}"),
    }
}

const SQUARE: &str = "[[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]";
const RECTANGLE: &str = "[[-2.0, -0.7], [2.0, -0.7], [2.0, 0.7], [-2.0, 0.7]]";
/// Edges 0, 1, 2; vertex `v` is opposite edge `(v + 1) mod 3`.
const TRIANGLE: &str = "[[-1.0, 0.0], [1.0, 0.0], [0.0, 1.7320508075688772]]";

/// The best usable complete design's edges per jaw, after all runs in this process.
fn best_edges(problem: &GraspProblem) -> [BTreeSet<usize>; 2] {
    let settings = MultistartSettings::default();
    let outcomes: Vec<RunOutcome> = (0..problem.restarts)
        .map(|r| multistart::run(problem, r, &settings))
        .collect();
    let best = multistart::best(outcomes, 1);
    let best = best.first().filter(|o| o.is_complete()).expect("a design");
    let contacts = best.grasps[0].contacts.as_ref().expect("recorded contacts");
    let mut edges = [BTreeSet::new(), BTreeSet::new()];
    for c in contacts {
        edges[c.jaw].insert(c.edge);
    }
    edges
}

/// Each jaw on one face, the two faces opposite.
fn assert_opposite_faces(edges: &[BTreeSet<usize>; 2]) {
    assert_eq!(edges[0].len(), 1, "{edges:?}");
    assert_eq!(edges[1].len(), 1, "{edges:?}");
    let (a, b) = (edges[0].first().unwrap(), edges[1].first().unwrap());
    assert_eq!((a + 2) % 4, *b, "{edges:?}");
}

#[test]
fn the_file_forms_read_validate_and_expand() {
    let p = parse(&one_object(SQUARE, "\"auto\"", 2));
    assert_eq!(p.objects[0].auto.map(|a| a.per_jaw), Some([2, 2]));
    assert!(p.objects[0].object.contacts.is_empty());
    let text = write_problem(&Problem::Grasp(p.clone()), Format::Toml).unwrap();
    assert!(text.contains("contacts = \"auto\""), "{text}");
    assert_eq!(parse(&text), p);
    let q = parse(&one_object(SQUARE, "{ auto = [1, 3] }", 2));
    assert_eq!(q.objects[0].auto.map(|a| a.per_jaw), Some([1, 3]));
    let text = write_problem(&Problem::Grasp(q.clone()), Format::Toml).unwrap();
    assert_eq!(parse(&text), q);
    let bad = |contacts: &str, field: &str| {
        let e = parse_str(
            &one_object(SQUARE, contacts, 2),
            Format::Toml,
            "t.toml".as_ref(),
        )
        .unwrap_err();
        assert_eq!(e.field().unwrap().to_string(), field, "{e}");
    };
    bad("\"automatic\"", "objects[0].contacts");
    bad("{ auto = [0, 1] }", "objects[0].contacts.auto[0]");
    bad("{ auto = [1, 5] }", "objects[0].contacts.auto[1]");
}

#[test]
fn the_screen_of_a_square_puts_opposite_faces_first() {
    let p = parse(&one_object(SQUARE, "{ auto = [1, 1] }", 2));
    let internal = Scale::of(&p).to_internal(&p);
    let c = auto::candidates(&internal, 0, &AutoSettings::default());
    // Adjacent faces are 90 degrees apart: outside every friction cone (mu = 0.3).
    assert_eq!(c.len(), 4, "{c:?}");
    for cand in &c {
        assert_eq!(
            (cand.contacts[0].edge + 2) % 4,
            cand.contacts[1].edge,
            "{c:?}"
        );
    }
}

#[test]
fn a_square_and_a_rectangle_are_held_by_opposite_faces() {
    assert_opposite_faces(&best_edges(&parse(&one_object(SQUARE, "\"auto\"", 6))));
    assert_opposite_faces(&best_edges(&parse(&one_object(RECTANGLE, "\"auto\"", 6))));
}

#[test]
fn an_equilateral_triangle_is_held_by_a_face_and_the_opposite_vertex() {
    let edges = best_edges(&parse(&one_object(TRIANGLE, "\"auto\"", 6)));
    let (face, vertex) = if edges[0].len() == 1 {
        (&edges[0], &edges[1])
    } else {
        (&edges[1], &edges[0])
    };
    assert_eq!(face.len(), 1, "{edges:?}");
    let f = *face.first().unwrap();
    // The vertex opposite edge f lies between the two other edges.
    let others: BTreeSet<usize> = (0..3).filter(|&e| e != f).collect();
    assert_eq!(vertex, &others, "{edges:?}");
}

/// The solution without its timing field.
fn without_seconds(path: &Path) -> Value {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("seconds");
    v
}

#[test]
fn jobs_and_shards_give_the_same_auto_result() {
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("two.toml");
    let text = format!(
        "kind = \"grasp\"\ntorque_robust = true\nrestarts = 4\nkeep = 2\n\
         [[objects]]\npolygon = {SQUARE}\npose = [0.0, 0.0, 0.0]\ncontacts = \"auto\"\n\
         [[objects]]\npolygon = {{ regular = 6, radius = 1.0 }}\npose = [4.0, 0.0, 0.0]\n\
         contacts = \"auto\"\n"
    );
    std::fs::write(&problem, text).unwrap();
    let solve = |out: &str, extra: &[&str]| {
        let o = effopt()
            .arg("solve")
            .arg(&problem)
            .arg("--out")
            .arg(dir.path().join(out))
            .args(["--quiet"])
            .args(extra)
            .output()
            .unwrap();
        assert!(matches!(o.status.code(), Some(0) | Some(3)), "{o:?}");
    };
    solve("one", &["--jobs", "1"]);
    solve("two", &["--jobs", "2", "--no-figures"]);
    solve("s0", &["--jobs", "1", "--shard", "0/2", "--no-figures"]);
    solve("s1", &["--jobs", "2", "--shard", "1/2", "--no-figures"]);
    effopt()
        .arg("merge")
        .arg(dir.path().join("s0"))
        .arg(dir.path().join("s1"))
        .arg("--out")
        .arg(dir.path().join("merged"))
        .arg("--quiet")
        .assert()
        .success();
    let one = without_seconds(&dir.path().join("one/solution.json"));
    let kept = one["solutions"].as_array().unwrap();
    assert!(!kept.is_empty(), "{one}");
    for g in kept[0]["grasps"].as_array().unwrap() {
        assert_eq!(g["contacts"].as_array().unwrap().len(), 4, "{g}");
    }
    assert_eq!(one, without_seconds(&dir.path().join("two/solution.json")));
    assert_eq!(
        one,
        without_seconds(&dir.path().join("merged/solution.json"))
    );
    // The design verifies with the contacts it chose, and its figure was drawn.
    effopt()
        .arg("verify")
        .arg(&problem)
        .arg(dir.path().join("one/solution.json"))
        .assert()
        .success();
    assert!(dir.path().join("one/grasp-1.svg").exists());
}

#[test]
fn an_object_without_a_stable_grasp_ends_infeasible_and_says_which() {
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("triangle.toml");
    // One contact per jaw on a triangle: two faces 120 degrees apart, never opposed within
    // friction cones of half-angle atan(0.3).
    let text = format!(
        "kind = \"grasp\"\nrestarts = 2\nkeep = 1\n\
         [[objects]]\npolygon = {SQUARE}\npose = [0.0, 0.0, 0.0]\ncontacts = \"auto\"\n\
         [[objects]]\npolygon = {TRIANGLE}\npose = [4.0, 0.0, 0.0]\n\
         contacts = {{ auto = [1, 1] }}\n"
    );
    std::fs::write(&problem, text).unwrap();
    let o = effopt()
        .arg("solve")
        .arg(&problem)
        .arg("--out")
        .arg(dir.path().join("out"))
        .args(["--no-figures", "--jobs", "1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(3), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("infeasible: object 1 admits no stable grasp"),
        "{err}"
    );
    let solution = without_seconds(&dir.path().join("out/solution.json"));
    assert!(solution["solutions"].as_array().unwrap().is_empty());
    assert!(
        solution["infeasible"]
            .as_str()
            .unwrap()
            .starts_with("object 1 admits no stable grasp"),
        "{solution}"
    );
}

#[test]
fn check_reports_the_auto_objects_without_solving() {
    let dir = tempfile::tempdir().unwrap();
    let problem = dir.path().join("mixed.toml");
    let text = format!(
        "kind = \"grasp\"\nrestarts = 2\nkeep = 1\n\
         [[objects]]\npolygon = {SQUARE}\npose = [0.0, 0.0, 0.0]\n\
         contacts = {{ auto = [1, 1] }}\n\
         [[objects]]\npolygon = {SQUARE}\npose = [4.0, 0.0, 0.0]\n\
         contacts = [{{ edge = 3, jaw = 0 }}, {{ edge = 1, jaw = 1 }}]\n\
         [[objects]]\npolygon = {TRIANGLE}\npose = [8.0, 0.0, 0.0]\ncontacts = \"auto\"\n"
    );
    std::fs::write(&problem, text).unwrap();
    let o = effopt()
        .arg("check")
        .arg(&problem)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{o:?}");
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    // 2 (auto) + 2 (hand) + 4 (auto: two per jaw).
    assert_eq!(v["contacts"], 8, "{v}");
    let auto = v["auto"].as_array().unwrap();
    assert_eq!(auto.len(), 2, "{v}");
    assert_eq!(auto[0]["object"], 0);
    assert_eq!(auto[0]["per_jaw"], serde_json::json!([1, 1]));
    // One edge per jaw, distinct: 4 x 3.
    assert_eq!(auto[0]["assignments"], 12, "{v}");
    assert_eq!(auto[1]["object"], 2);
    let (n, r) = (
        auto[1]["assignments"].as_u64().unwrap(),
        auto[1]["reachable"].as_u64().unwrap(),
    );
    // Two contacts per jaw on a triangle: one edge or two per jaw, the jaws' edges disjoint.
    assert!(n > 0 && r > 0 && r <= n, "{v}");
    let o = effopt().arg("check").arg(&problem).output().unwrap();
    let text = String::from_utf8_lossy(&o.stderr).to_string() + &String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("object 0 auto (1, 1 per jaw): 12 assignments"),
        "{text}"
    );
}

#[test]
fn auto_starts_are_qp_feasible_from_the_screen() {
    // Two contacts per jaw on the compact example's objects: random edge positions made some
    // starts infeasible (both contacts of a face near one end); the screen's do not.
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/problems/grasp-compact-auto.toml"
    );
    let problem = match effopt::io::load_problem(path) {
        Ok(Problem::Grasp(p)) => p,
        other => panic!("{other:?}"),
    };
    let internal = Scale::of(&problem).to_internal(&problem);
    let settings = MultistartSettings::default();
    let plan = auto::plan(&internal, &settings.auto);
    for run in 0..40 {
        let choice = auto::assign(&plan, problem.seed, run, auto::Strategy::Sample);
        let resolved = auto::resolve(&internal, &plan, &choice);
        let hints: Vec<Option<multistart::StartHint>> = plan
            .objects
            .iter()
            .zip(&choice)
            .map(|(c, i)| {
                let cand = &c.as_ref()?[(*i)?];
                Some(multistart::StartHint {
                    theta: cand.theta,
                    t: cand.contacts.iter().map(|c| c.t).collect(),
                })
            })
            .collect();
        let start = multistart::make_start_from(&resolved, run, &settings, &hints);
        assert!(start.report.feasible, "run {run}: {:?}", start.report);
        assert_eq!(
            start,
            multistart::make_start_from(&resolved, run, &settings, &hints)
        );
    }
}

#[test]
fn the_rounds_spend_the_second_round_on_the_first_rounds_best() {
    let mut problem = parse(&one_object(RECTANGLE, "\"auto\"", 6));
    problem.torque_robust = true;
    let settings = MultistartSettings::default();
    let outcomes = auto::rounds::design_in_rounds(&problem, &settings, 2);
    assert_eq!(outcomes.len(), 6);
    assert_eq!(
        outcomes.iter().map(|o| o.run).collect::<Vec<_>>(),
        (0..6).collect::<Vec<_>>()
    );
    let internal = Scale::of(&problem).to_internal(&problem);
    let plan = auto::plan(&internal, &settings.auto);
    let first = auto::rounds::first_round(6);
    let elite = auto::rounds::elite_assignments(&plan, &outcomes[..first], 2);
    assert!(!elite.is_empty(), "{outcomes:?}");
    for o in &outcomes[first..] {
        let a = auto::rounds::assignment_of(&plan, o).expect("a candidate's contacts");
        assert!(elite.contains(&a), "run {}: {a:?} not in {elite:?}", o.run);
    }
    // The same runs again give the same outcomes (seconds aside).
    let again = auto::rounds::design_in_rounds(&problem, &settings, 2);
    for (a, b) in outcomes.iter().zip(&again) {
        assert_eq!((a.status, a.cost, &a.grasps), (b.status, b.cost, &b.grasps));
    }
}

/// With one non-penetration row per contact and other object
/// (`GraspSettings::member_rows`), run 6 of the torque-robust auto example converges:
/// `Solve_Succeeded` at the reported point, which passes the exact check, below the
/// hand-assigned file's best (16.4766 in internal units, docs/auto-contacts.md).
#[test]
fn member_rows_let_a_torque_robust_auto_run_converge() {
    let path = format!(
        "{}/problems/grasp-torque-auto.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let Problem::Grasp(p) = effopt::io::load_problem(&path).unwrap() else {
        panic!("not a grasp problem");
    };
    let mut settings = MultistartSettings::default();
    settings.nlp.member_rows = true;
    let out = multistart::run(&p, 6, &settings);
    assert_eq!(out.status, effopt::nlp::Status::Solved, "{out:?}");
    assert_eq!(
        out.termination.ipopt.as_deref(),
        Some("Solve_Succeeded"),
        "{out:?}"
    );
    assert!(out.max_violation.is_some_and(|v| v <= 1e-6));
    let cost = out.cost.unwrap();
    assert!(cost < 16.4766, "{cost}");
}
