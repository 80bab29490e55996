//! `solution.json` files read into the solution types (poses as `Pose`, points as `Point2`) and
//! written again are the same bytes: the files in tests/data/solutions were written by
//! `effopt solve` when the solution types held `[f64; 3]` and `[f64; 2]` arrays (square-slide,
//! box-tipping and grasp-compact-auto of problems/).

use effopt::contact::ContactSolution;
use effopt::grasp::solution::GraspSolution;
use effopt::io::write_json_atomic;
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::Path;

fn data(name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/solutions")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Reads `name` as `T`, writes it with the library's writer and returns (read value, bytes
/// written), asserting the bytes are the file's.
fn round_trip<T: DeserializeOwned + Serialize>(name: &str) -> (T, serde_json::Value) {
    let before = data(name);
    let value: T = serde_json::from_slice(&before).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("solution.json");
    write_json_atomic(&out, &value).unwrap();
    let after = std::fs::read(&out).unwrap();
    assert!(
        after == before,
        "{name}: written again, the file differs (first difference at byte {})",
        before
            .iter()
            .zip(&after)
            .take_while(|(a, b)| a == b)
            .count()
    );
    (value, serde_json::from_slice(&before).unwrap())
}

#[test]
fn contact_solutions_are_written_back_byte_for_byte() {
    for name in ["square-slide.json", "box-tipping.json"] {
        let (s, raw): (ContactSolution, _) = round_trip(name);
        // The typed values are the file's arrays.
        let last = s.effector.len() - 1;
        assert_eq!(
            s.effector[last].theta,
            raw["effector"][last][2].as_f64().unwrap()
        );
        assert_eq!(s.effector[0].x, raw["effector"][0][0].as_f64().unwrap());
        assert_eq!(
            s.surfaces[0][1].y,
            raw["surfaces"][0][1][1].as_f64().unwrap()
        );
        assert_eq!(s.surfaces.len(), raw["surfaces"].as_array().unwrap().len());
    }
}

#[test]
fn grasp_solutions_are_written_back_byte_for_byte() {
    let (s, raw): (GraspSolution, _) = round_trip("grasp-compact-auto.json");
    let best = &s.solutions[0];
    let jaws = best.jaws.as_ref().expect("the best design has jaws");
    assert_eq!(
        jaws[1][2].x,
        raw["solutions"][0]["jaws"][1][2][0].as_f64().unwrap()
    );
    let g = &best.grasps[1];
    assert_eq!(
        g.effector.y,
        raw["solutions"][0]["grasps"][1]["effector"][1]
            .as_f64()
            .unwrap()
    );
    // A design without jaws writes no `jaws` key, and reads back as `None`.
    let mut jawless = best.clone();
    jawless.jaws = None;
    let text = serde_json::to_string(&jawless).unwrap();
    assert!(!text.contains("\"jaws\""));
    let back: effopt::grasp::solution::GripperSolution = serde_json::from_str(&text).unwrap();
    assert_eq!(back, jawless);
}

#[test]
fn an_array_of_the_wrong_length_is_refused() {
    let text = String::from_utf8(data("square-slide.json")).unwrap();
    let raw: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mut bad = raw.clone();
    bad["effector"][0] = serde_json::json!([0.0, 1.0]);
    let err = serde_json::from_value::<ContactSolution>(bad).unwrap_err();
    assert!(err.to_string().contains("length 3"), "{err}");
    let mut bad = raw;
    bad["surfaces"][0][0] = serde_json::json!([0.0, 1.0, 2.0]);
    assert!(serde_json::from_value::<ContactSolution>(bad).is_err());
}

#[test]
fn an_unchecked_point_writes_null_and_reads_back_as_not_checked() {
    // A stop that cut the exact check short: `max_violation` (and a phi-reading objective)
    // not known, `null` in the file, NaN in memory; written again, `null` again.
    let text = String::from_utf8(data("square-slide.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["status"] = "interrupted".into();
    v["max_violation"] = serde_json::Value::Null;
    v["objective"] = serde_json::Value::Null;
    let s: ContactSolution = serde_json::from_value(v).unwrap();
    assert!(!s.checked() && s.max_violation.is_nan() && s.objective.is_nan());
    let back = serde_json::to_value(&s).unwrap();
    assert!(
        back["max_violation"].is_null() && back["objective"].is_null(),
        "{back}"
    );
    // A checked point's numbers stay numbers.
    let s: ContactSolution = serde_json::from_str(&text).unwrap();
    assert!(s.checked() && s.max_violation.is_finite());
    // Any other non-number is still refused.
    let bad = text.replacen(
        "\"max_violation\": ",
        "\"max_violation\": \"x\", \"_\": ",
        1,
    );
    assert!(serde_json::from_str::<ContactSolution>(&bad).is_err());
}
