//! The size limits that keep a hostile file from exhausting memory or time: steps,
//! vertices (per shorthand, per list and in total), contacts per step, obstacles, cost terms,
//! grasp objects, restarts, iterations and the file's size in bytes; each is refused before any
//! work, naming the field and the limit.

use crate::{contact, effopt, grasp, refused, solve_refused, GRASP};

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
