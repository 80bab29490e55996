//! Fuzzing regressions: every input that made a fuzz target fail, replayed through the very
//! check the target runs (`fuzz/checks/*.rs`, included here with `#[path]`), plus the committed
//! seed corpora as a smoke test of the checks themselves. Crash inputs live in
//! `tests/data/fuzz/<target>/`; see docs/fuzzing.md for how they were found.

#[path = "../fuzz/checks/parse_problem.rs"]
mod parse_problem;
#[path = "../fuzz/checks/polygon.rs"]
mod polygon;

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

fn input(target: &str, name: &str) -> Vec<u8> {
    let path = root().join("tests/data/fuzz").join(target).join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no files in {}", dir.display());
    files
}

#[test]
fn parse_problem_seed_corpus_passes_the_check() {
    for f in files_in(&root().join("fuzz/seeds/parse_problem")) {
        parse_problem::run(&std::fs::read(&f).unwrap());
    }
}

#[test]
fn polygon_seed_corpus_passes_the_check() {
    for f in files_in(&root().join("fuzz/seeds/polygon")) {
        polygon::run(&std::fs::read(&f).unwrap());
    }
}

// Findings of the fuzz runs of 2026-12-14 (docs/fuzzing.md, "Findings"). Each replays its
// input through the strict check (no known finding tolerated); all are fixed and must pass.

/// Finding 1: `Polygon::new` accepts features far below the numerical resolution (here a vertex
/// 7e-304 from a non-incident edge); `i_overlay` snaps it onto the edge, the union pinches, and
/// `sweep` keeps only the largest piece: a sweep by distance 0 loses area 1 of 7.86.
#[test]
fn polygon_sweep_drops_pinched_part() {
    polygon::run_strict(&input("polygon", "sweep-drops-pinched-part.bin"));
}

/// Finding 1 again: an edge 1.7e-313 long (distinct vertices by a subnormal) gives an infinite
/// edge normal, so the composite's gradient at a boundary point is `[-inf, -inf]`.
#[test]
fn polygon_subnormal_edge_gives_infinite_gradient() {
    polygon::run_strict(&input("polygon", "infinite-gradient-denormal-edge.bin"));
}

/// Finding 1 again: a polygon 1.4e-76 across swept by 1.24 vanishes in the grid of the sweep's
/// bounds, and `sweep` fails with "at least 3 vertices, got 0".
#[test]
fn polygon_sweep_of_tiny_polygon_fails() {
    polygon::run_strict(&input("polygon", "sweep-of-tiny-polygon-fails.bin"));
}

/// Finding 2: at a point within rounding of an edge the composite's point gradient is
/// `(p - closest) / distance` with both at rounding level: `[2, 0]`, neither unit nor normal to
/// the edge (whose outward normal is `[0, -1]`).
#[test]
fn composite_gradient_unit_at_boundary() {
    polygon::run_strict(&input("polygon", "gradient-not-unit-on-boundary.bin"));
}

/// Finding 3: coordinates near 1e197 are accepted; the shoelace products overflow and the
/// accepted polygon's area is NaN.
#[test]
fn polygon_huge_coordinates_area_nan() {
    polygon::run_strict(&input("polygon", "area-nan-huge-coordinates.bin"));
}

/// Finding 3 again: coordinates near 4e117 give a finite area but an infinite centroid.
#[test]
fn polygon_huge_coordinates_centroid_inf() {
    polygon::run_strict(&input("polygon", "centroid-overflow-huge-coordinates.bin"));
}

/// Finding 4: a well-resolved four-vertex polygon swept by 0.0039 along (-1, -1): the union's
/// outer loop touches itself and `sweep` fails with "edges 6 and 7 intersect".
#[test]
fn polygon_sweep_outline_not_simple() {
    polygon::run_strict(&input("polygon", "sweep-outline-not-simple.bin"));
}

/// Finding 5: an empty JSON file reports `fuzz.json:1:0`: serde_json's column 0 is passed
/// through, though columns count from 1.
#[test]
fn parse_empty_json_location_column_from_one() {
    parse_problem::run_strict(&input("parse_problem", "empty-json-column-zero.json"));
}

/// Finding 6: two coincident members; the inside query's closest point is a "crossing" of
/// nearly parallel edges (determinant 4e-314, not zero), so the gradient split divides by it
/// and the pose gradients are `[NaN, NaN, NaN]`.
#[test]
fn composite_crossing_pose_gradient_finite() {
    polygon::run_strict(&input("polygon", "crossing-pose-gradient-nan.bin"));
}

/// Finding 7: a sliver triangle (width about 1.4e-9 of its 105 length, accepted by
/// `Polygon::new`) swept by distance 0: the region went through the Boolean engine, whose grid
/// snapped it to nothing, and `sweep` failed with "a polygon needs at least 3 vertices, got 0".
#[test]
fn polygon_sweep_by_zero_of_sliver() {
    polygon::run_strict(&input("polygon", "sweep-by-zero-of-sliver-fails.bin"));
}

/// Finding 8: the union of posed members loses a small member entirely (area 0 against the
/// member's 1.5e-5).
#[test]
fn polygon_union_keeps_a_tiny_member() {
    polygon::run_strict(&input("polygon", "union-loses-a-tiny-member.bin"));
}

/// Finding 9: the sliver triangle of finding 7 swept by 0.0039 along x: the sweep's outline
/// cleaning took the sliver's tips for zero-width spikes and left 2 vertices. `Polygon::new`
/// now refuses spikes narrower than `SPIKE_RESOLUTION`, the cleaning's own threshold.
#[test]
fn polygon_sweep_of_sliver_keeps_its_tips() {
    polygon::run_strict(&input("polygon", "sweep-of-sliver-loses-its-tips.bin"));
}

/// Finding 10: a triangle 0.0039 across swept by 115: the outline's cleaning dropped a vertex
/// that is flat at the sweep's scale but spans 1.8e-5 of area, and the swept area fell below
/// `d w` by 4e-5 of it.
#[test]
fn polygon_long_sweep_keeps_its_area() {
    polygon::run_strict(&input("polygon", "long-sweep-loses-area.bin"));
}

/// Finding 11: a query point 4.5e-160 from an edge: the offset's squared norm underflowed to a
/// subnormal and the gradient `offset / |offset|` had length 0.9999975.
#[test]
fn composite_gradient_unit_at_a_tiny_offset() {
    polygon::run_strict(&input("polygon", "gradient-not-unit-tiny-offset.bin"));
}

/// Finding 12 (introduced by the fix of 11 and found by the next run): a query 2.8e-309 from a
/// vertex, a subnormal offset whose length `hypot` now measures exactly; `1 / r` overflowed and
/// the gradient was `[inf, NaN]`.
#[test]
fn composite_gradient_finite_at_a_subnormal_offset() {
    polygon::run_strict(&input("polygon", "gradient-nan-subnormal-offset.bin"));
}
