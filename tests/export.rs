//! Exports re-read and checked: STL watertight with outward normals and the right volume; DXF
//! and SVG outlines parsed back and compared with the profile.

#[path = "render_fixtures/mod.rs"]
mod fixtures;

use std::collections::HashMap;

use effopt::render::{
    dxf, effector_profile, jaw_profiles, stl_binary, svg_outline, Profile, ProfileOptions, Region,
};
use nalgebra::{Point2, Vector3};
use resvg::tiny_skia::PathSegment;
use resvg::usvg;

/// Profiles to export: both contact test problems, the two jaws, and a square with a hole.
fn profiles() -> Vec<(String, Profile)> {
    let mut out = Vec::new();
    for (problem, motion) in [
        fixtures::cam(),
        fixtures::square_slide(),
        fixtures::bar_pinch(),
    ] {
        let (p, report) = effector_profile(&problem, &motion, &ProfileOptions::default()).unwrap();
        assert!(report.passed(), "{report}");
        out.push((problem.name.clone().unwrap(), p));
    }
    let (_, design) = fixtures::two_object_grasp();
    let [j0, j1] = jaw_profiles(&design).unwrap();
    out.push(("jaw 0".into(), j0));
    out.push(("jaw 1".into(), j1));
    let mut hole = fixtures::rect(1.0, 1.0, 2.0, 3.0);
    hole.reverse();
    out.push((
        "frame".into(),
        Profile {
            regions: vec![Region {
                outer: fixtures::rect(0.0, 0.0, 3.0, 4.0),
                holes: vec![hole],
            }],
        },
    ));
    out
}

struct Mesh {
    /// Triangles as indices into welded vertices, plus the stored normal.
    tris: Vec<([usize; 3], Vector3<f64>)>,
    verts: Vec<Vector3<f64>>,
}

/// Parses a binary STL and welds vertices with bit-identical coordinates.
fn read_stl(bytes: &[u8]) -> Mesh {
    assert!(bytes.len() >= 84);
    let count = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as usize;
    assert_eq!(bytes.len(), 84 + 50 * count, "record layout");
    let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
    let mut index: HashMap<[u32; 3], usize> = HashMap::new();
    let mut verts = Vec::new();
    let mut tris = Vec::new();
    for t in 0..count {
        let base = 84 + 50 * t;
        let normal = Vector3::new(f(base) as f64, f(base + 4) as f64, f(base + 8) as f64);
        let mut ids = [0; 3];
        for (v, id) in ids.iter_mut().enumerate() {
            let o = base + 12 + 12 * v;
            let key = [f(o).to_bits(), f(o + 4).to_bits(), f(o + 8).to_bits()];
            *id = *index.entry(key).or_insert_with(|| {
                verts.push(Vector3::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64));
                verts.len() - 1
            });
        }
        tris.push((ids, normal));
    }
    Mesh { tris, verts }
}

#[test]
fn stl_is_watertight_outward_and_has_area_times_depth_volume() {
    let depth = 0.7;
    for (name, profile) in profiles() {
        assert_closed_outward_mesh(&name, &profile, depth);
    }
}

/// STL of `profile` at `depth`: watertight, consistently wound, outward, volume area x depth.
fn assert_closed_outward_mesh(name: &str, profile: &Profile, depth: f64) {
    let mesh = read_stl(&stl_binary(profile, depth).unwrap());
    // Every directed edge exactly once and its reverse exactly once: each undirected edge
    // is in exactly two triangles, wound consistently.
    let mut directed: HashMap<(usize, usize), usize> = HashMap::new();
    for (t, _) in &mesh.tris {
        assert!(
            t[0] != t[1] && t[1] != t[2] && t[0] != t[2],
            "{name}: degenerate triangle"
        );
        for j in 0..3 {
            *directed.entry((t[j], t[(j + 1) % 3])).or_default() += 1;
        }
    }
    for (&(a, b), &c) in &directed {
        assert_eq!(c, 1, "{name}: edge {a}->{b} used {c} times");
        assert_eq!(
            directed.get(&(b, a)),
            Some(&1),
            "{name}: edge {a}-{b} is on the boundary"
        );
    }
    // Stored normals agree with the winding; the signed volume is positive (outward).
    let mut volume = 0.0;
    for (t, n) in &mesh.tris {
        let [a, b, c] = t.map(|i| mesh.verts[i]);
        let w = (b - a).cross(&(c - a));
        assert!(w.norm() > 0.0);
        assert!(
            n.dot(&w.normalize()) > 0.999,
            "{name}: normal disagrees with winding"
        );
        volume += a.dot(&b.cross(&c)) / 6.0;
    }
    let expected = profile.area() * depth;
    assert!(volume > 0.0, "{name}: inward normals");
    assert!(
        (volume - expected).abs() <= 1e-5 * expected,
        "{name}: volume {volume} vs area x depth {expected}"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
    /// Star-shaped polygons (simple by construction) with a smaller concentric star hole.
    #[test]
    fn random_star_profiles_extrude_to_closed_meshes(
        radii in proptest::collection::vec(0.5f64..2.0, 5..14),
        hole in proptest::bool::ANY,
        depth in 0.1f64..3.0,
    ) {
        let n = radii.len();
        let star = |scale: f64| -> Vec<Point2<f64>> {
            (0..n)
                .map(|j| {
                    let a = std::f64::consts::TAU * j as f64 / n as f64;
                    Point2::new(scale * radii[j] * a.cos(), scale * radii[j] * a.sin())
                })
                .collect()
        };
        let holes = if hole {
            let mut h = star(0.2);
            h.reverse();
            vec![h]
        } else {
            Vec::new()
        };
        let profile = Profile { regions: vec![Region { outer: star(1.0), holes }] };
        assert_closed_outward_mesh("star", &profile, depth);
    }
}

#[test]
fn stl_rejects_bad_depth() {
    let (_, p) = profiles().remove(2);
    assert!(stl_binary(&p, 0.0).is_err());
    assert!(stl_binary(&p, f64::NAN).is_err());
}

/// Reads the closed POLYLINEs of a DXF: (layer, vertices).
fn read_dxf(text: &str) -> Vec<(String, Vec<Point2<f64>>)> {
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len() % 2, 0, "group code / value pairs");
    let pairs: Vec<(i32, &str)> = lines
        .chunks(2)
        .map(|c| (c[0].trim().parse().expect("group code"), c[1].trim()))
        .collect();
    assert!(pairs
        .windows(2)
        .any(|w| w[0] == (9, "$ACADVER") && w[1] == (1, "AC1009")));
    assert_eq!(pairs.last(), Some(&(0, "EOF")));
    let mut out: Vec<(String, Vec<Point2<f64>>)> = Vec::new();
    let mut i = 0;
    while i < pairs.len() {
        if pairs[i] == (0, "POLYLINE") {
            let mut layer = String::new();
            let mut closed = false;
            i += 1;
            while pairs[i].0 != 0 {
                match pairs[i].0 {
                    8 => layer = pairs[i].1.to_string(),
                    70 => closed = pairs[i].1.parse::<i32>().unwrap() & 1 == 1,
                    _ => {}
                }
                i += 1;
            }
            assert!(closed, "closed polyline");
            let mut verts = Vec::new();
            while pairs[i] == (0, "VERTEX") {
                let (mut x, mut y) = (f64::NAN, f64::NAN);
                i += 1;
                while pairs[i].0 != 0 {
                    match pairs[i].0 {
                        10 => x = pairs[i].1.parse().unwrap(),
                        20 => y = pairs[i].1.parse().unwrap(),
                        _ => {}
                    }
                    i += 1;
                }
                verts.push(Point2::new(x, y));
            }
            assert_eq!(pairs[i], (0, "SEQEND"));
            out.push((layer, verts));
        }
        i += 1;
    }
    out
}

fn assert_same_loop(name: &str, got: &[Point2<f64>], want: &[Point2<f64>], tol: f64) {
    assert_eq!(got.len(), want.len(), "{name}: vertex count");
    for (g, w) in got.iter().zip(want) {
        assert!((g - w).norm() <= tol, "{name}: {g} vs {w}");
    }
}

#[test]
fn dxf_reads_back_as_the_profile() {
    for (name, profile) in profiles() {
        let read = read_dxf(&dxf(&profile));
        let want: Vec<(&str, &[Point2<f64>])> = profile
            .regions
            .iter()
            .flat_map(|r| {
                r.loops()
                    .enumerate()
                    .map(|(j, l)| (if j == 0 { "OUTLINE" } else { "HOLES" }, l))
            })
            .collect();
        assert_eq!(read.len(), want.len(), "{name}: loop count");
        for ((layer, got), (wlayer, w)) in read.iter().zip(&want) {
            assert_eq!(layer, wlayer);
            assert_same_loop(&name, got, w, 1e-8);
        }
    }
}

#[test]
fn svg_outline_reads_back_as_the_profile() {
    for (name, profile) in profiles() {
        let text = svg_outline(&profile, &name);
        let doc = roxmltree::Document::parse(&text).unwrap();
        assert!(doc
            .root_element()
            .attribute("width")
            .unwrap()
            .ends_with("mm"));
        let tree = usvg::Tree::from_str(&text, &usvg::Options::default()).unwrap();
        let mut loops: Vec<Vec<Point2<f64>>> = Vec::new();
        collect_loops(tree.root(), &mut loops);
        // usvg gives page coordinates (mm converted to px); undo the viewBox mapping ourselves.
        let vb: Vec<f64> = doc
            .root_element()
            .attribute("viewBox")
            .unwrap()
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        let (sx, sy) = (
            vb[2] / tree.size().width() as f64,
            vb[3] / tree.size().height() as f64,
        );
        for l in &mut loops {
            for p in l.iter_mut() {
                // p holds (page x, -page y); user (x, -y) = vb origin + page * scale.
                *p = Point2::new(vb[0] + p.x * sx, -(vb[1] + (-p.y) * sy));
            }
        }
        let want: Vec<&[Point2<f64>]> = profile.loops().collect();
        assert_eq!(loops.len(), want.len(), "{name}: loop count");
        let scale = profile
            .loops()
            .flatten()
            .map(|p| p.x.abs().max(p.y.abs()))
            .fold(1.0, f64::max);
        for (got, w) in loops.iter().zip(want) {
            // usvg keeps f32 coordinates (and scales mm to px); the outline has 6 decimals.
            let mut got = got.clone();
            if got.len() == w.len() + 1 && (got[0] - got[got.len() - 1]).norm() < 1e-6 {
                got.pop();
            }
            assert_same_loop(&name, &got, w, 1e-5 * scale);
        }
    }
}

/// Path loops of a usvg group, recursively, in page coordinates with y negated.
fn collect_loops(group: &usvg::Group, loops: &mut Vec<Vec<Point2<f64>>>) {
    for node in group.children() {
        match node {
            usvg::Node::Group(g) => collect_loops(g, loops),
            usvg::Node::Path(path) => {
                let ts = path.abs_transform();
                for seg in path.data().segments() {
                    let pt = |mut p: resvg::tiny_skia::Point| {
                        ts.map_point(&mut p);
                        Point2::new(p.x as f64, -(p.y as f64))
                    };
                    match seg {
                        PathSegment::MoveTo(p) => loops.push(vec![pt(p)]),
                        PathSegment::LineTo(p) => loops.last_mut().unwrap().push(pt(p)),
                        PathSegment::Close => {}
                        other => panic!("unexpected segment {other:?}"),
                    }
                }
            }
            _ => {}
        }
    }
}
