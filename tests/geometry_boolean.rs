//! Unions, differences and sweeps against Monte Carlo estimates and independent membership
//! tests (winding numbers; segment-polygon intersection for sweeps).

mod geometry_support;

use effopt::geometry::boolean::{
    self, difference, regions_contain, total_area, union, union_posed,
};
use effopt::geometry::sweep::{sweep, sweep_region};
use effopt::geometry::Polygon;
use geometry_support::*;
use nalgebra::{Point2, Vector2};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

/// Monte Carlo: uniform samples in the box; checks that `region_test` agrees with `truth` on
/// every sample and that `area` is within 4 standard errors of the estimate.
fn monte_carlo(
    rng: &mut ChaCha8Rng,
    lo: Point2<f64>,
    hi: Point2<f64>,
    area: f64,
    region_test: impl Fn(&Point2<f64>) -> bool,
    truth: impl Fn(&Point2<f64>) -> bool,
) {
    let m = 20_000;
    let mut hits = 0usize;
    for _ in 0..m {
        let p = Point2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
        let t = truth(&p);
        assert_eq!(region_test(&p), t, "membership at {p:?}");
        hits += usize::from(t);
    }
    let box_area = (hi.x - lo.x) * (hi.y - lo.y);
    let frac = hits as f64 / m as f64;
    let est = frac * box_area;
    let se = box_area * (frac * (1.0 - frac) / m as f64).sqrt();
    assert!(
        (area - est).abs() <= 4.0 * se + 1e-9,
        "area {area} vs Monte Carlo {est} +- {se}"
    );
}

fn grown(lo: Point2<f64>, hi: Point2<f64>, g: f64) -> (Point2<f64>, Point2<f64>) {
    (
        Point2::new(lo.x - g, lo.y - g),
        Point2::new(hi.x + g, hi.y + g),
    )
}

#[test]
fn union_of_many_matches_monte_carlo() {
    let mut rng = rng(21);
    for (n, spread) in [(2, 0.8), (10, 2.0), (40, 4.0)] {
        let c = random_composite(&mut rng, n, spread, false);
        let loops: Vec<Vec<Point2<f64>>> = c.members().iter().map(world_vertices).collect();
        let u = union_posed(c.members().iter().map(|m| (m.polygon.as_ref(), m.pose)));
        let all: Vec<Point2<f64>> = loops.concat();
        let (lo, hi) = bounds(&all);
        let (lo, hi) = grown(lo, hi, 0.2);
        monte_carlo(
            &mut rng,
            lo,
            hi,
            total_area(&u),
            |p| regions_contain(&u, p),
            |p| loops.iter().any(|l| winding(p, l) != 0),
        );
        // The composite's own membership agrees too.
        for _ in 0..500 {
            let p = Point2::new(rng.random_range(lo.x..hi.x), rng.random_range(lo.y..hi.y));
            assert_eq!(c.contains(&p, None), regions_contain(&u, &p));
        }
    }
}

#[test]
fn union_with_holes_and_several_components() {
    let mut rng = rng(22);
    let ring = ring_composite(&mut rng, 12, 2.5);
    let mut loops: Vec<Vec<Point2<f64>>> = ring.members().iter().map(world_vertices).collect();
    // A far-away second component.
    loops.push(vec![
        Point2::new(10.0, 0.0),
        Point2::new(11.0, 0.0),
        Point2::new(10.5, 1.0),
    ]);
    let u = union(&loops);
    assert_eq!(u.len(), 2, "two components");
    assert_eq!(
        u.iter().map(|r| r.holes.len()).sum::<usize>(),
        1,
        "one hole"
    );
    monte_carlo(
        &mut rng,
        Point2::new(-4.0, -4.0),
        Point2::new(11.5, 4.0),
        total_area(&u),
        |p| regions_contain(&u, p),
        |p| loops.iter().any(|l| winding(p, l) != 0),
    );
}

#[test]
fn difference_matches_monte_carlo() {
    let mut rng = rng(23);
    for _ in 0..3 {
        let a = random_composite(&mut rng, 8, 2.0, false);
        let b = random_composite(&mut rng, 8, 2.0, false);
        let la: Vec<Vec<Point2<f64>>> = a.members().iter().map(world_vertices).collect();
        let lb: Vec<Vec<Point2<f64>>> = b.members().iter().map(world_vertices).collect();
        let d = difference(&union(&la), &union(&lb));
        monte_carlo(
            &mut rng,
            Point2::new(-1.2, -1.2),
            Point2::new(3.2, 3.2),
            total_area(&d),
            |p| regions_contain(&d, p),
            |p| la.iter().any(|l| winding(p, l) != 0) && !lb.iter().any(|l| winding(p, l) != 0),
        );
    }
    // A difference that cuts one region in two and one that makes a hole.
    let sq = |x0: f64, y0: f64, x1: f64, y1: f64| {
        vec![
            Point2::new(x0, y0),
            Point2::new(x1, y0),
            Point2::new(x1, y1),
            Point2::new(x0, y1),
        ]
    };
    let cut = difference(
        &union(&[sq(0.0, 0.0, 3.0, 1.0)]),
        &union(&[sq(1.0, -1.0, 2.0, 2.0)]),
    );
    assert_eq!(cut.len(), 2);
    assert!((total_area(&cut) - 2.0).abs() < 1e-9);
    let holed = difference(
        &union(&[sq(0.0, 0.0, 3.0, 3.0)]),
        &union(&[sq(1.0, 1.0, 2.0, 2.0)]),
    );
    assert_eq!(holed.len(), 1);
    assert_eq!(holed[0].holes.len(), 1);
    assert!((boolean::total_area(&holed) - 8.0).abs() < 1e-9);
}

/// Independent sweep membership: `p` is swept iff the segment from `p - d u` to `p` meets the
/// polygon (an endpoint inside, or the segment crossing an edge).
fn swept_truth(poly: &Polygon, shift: &Vector2<f64>, p: &Point2<f64>) -> bool {
    let q = p - shift;
    let v = poly.vertices();
    if winding(p, v) != 0 || winding(&q, v) != 0 {
        return true;
    }
    (0..v.len()).any(|e| {
        let (a, b) = poly.edge(e);
        effopt::geometry::polygon::segments_intersect(&q, p, &a, &b)
    })
}

#[test]
fn sweeps_match_monte_carlo() {
    let mut rng = rng(24);
    let convex = Polygon::new(
        (0..7)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 7.0;
                Point2::new(a.cos(), 0.6 * a.sin())
            })
            .collect(),
    )
    .unwrap();
    for poly in [
        convex,
        star(&mut rng, 11, 0.3, 1.0),
        star(&mut rng, 16, 0.2, 1.0),
    ] {
        for _ in 0..2 {
            let a: f64 = rng.random_range(-3.2..3.2);
            let dir = Vector2::new(a.cos(), a.sin()) * rng.random_range(0.5..3.0);
            let dist = rng.random_range(0.2..2.5);
            let shift = dir.normalize() * dist;
            let region = sweep_region(&poly, &dir, dist).unwrap();
            let (lo, hi) = bounds(
                &[
                    poly.vertices(),
                    &poly
                        .vertices()
                        .iter()
                        .map(|v| v + shift)
                        .collect::<Vec<_>>(),
                ]
                .concat(),
            );
            let (lo, hi) = grown(lo, hi, 0.1);
            monte_carlo(
                &mut rng,
                lo,
                hi,
                total_area(&region),
                |p| regions_contain(&region, p),
                |p| swept_truth(&poly, &shift, p),
            );
            let outline = sweep(&poly, &dir, dist).unwrap();
            let holes: f64 = region
                .iter()
                .flat_map(|r| r.holes.iter())
                .map(|h| -0.5 * effopt::geometry::polygon::signed_area2(h))
                .sum();
            assert!((outline.area() - (total_area(&region) + holes)).abs() < 1e-9);
        }
    }
}

#[test]
fn non_convex_sweep_can_enclose_a_hole() {
    // A C-shape with a lip: sweeping it up by 1 closes the mouth and leaves [1, 3] x [2, 3].
    let v = [
        [0., 0.],
        [4., 0.],
        [4., 2.5],
        [3., 2.5],
        [3., 1.],
        [1., 1.],
        [1., 3.],
        [4., 3.],
        [4., 4.],
        [0., 4.],
    ];
    let poly = Polygon::new(v.iter().map(|p| Point2::new(p[0], p[1])).collect()).unwrap();
    assert!((poly.area() - 11.5).abs() < 1e-12);
    let region = sweep_region(&poly, &Vector2::new(0.0, 2.0), 1.0).unwrap();
    assert_eq!(region.len(), 1);
    assert_eq!(region[0].holes.len(), 1);
    assert!((total_area(&region) - (4.0 * 5.0 - 2.0)).abs() < 1e-9);
    assert!(!regions_contain(&region, &Point2::new(2.0, 2.5)));
    let outline = sweep(&poly, &Vector2::new(0.0, 2.0), 1.0).unwrap();
    assert!(
        (outline.area() - 20.0).abs() < 1e-9,
        "the outline fills the hole"
    );
}
