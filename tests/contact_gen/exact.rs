//! A brute-force check of a motion against Problem (2.3), written without the library's
//! composite signed distance: the union of the other snapshots excludes a point exactly when
//! no member contains it in its interior, so non-penetration (2.2) is checked member by member
//! (`phi_union >= 0` iff every member's signed distance is `>= 0`), each with a crossing-number
//! inside test and the distance to the nearest edge. Validates the generator independently of
//! `contact::verify` (which shares the composite with the solver).

use effopt::contact::solution::ContactSolution;
use effopt::contact::ContactProblem;
use effopt::geometry::{Polygon, Pose};
use nalgebra::{Point2, Vector2};

/// The worst violation of each family of constraints.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Exact {
    pub continuity: f64,
    pub non_penetration: f64,
    pub obstacles: f64,
    pub rates: f64,
    pub fixed_dofs: f64,
}

impl Exact {
    pub fn max(&self) -> f64 {
        self.continuity
            .max(self.non_penetration)
            .max(self.obstacles)
            .max(self.rates)
            .max(self.fixed_dofs)
            .max(0.0)
    }
}

fn segment_distance(p: &Point2<f64>, a: &Point2<f64>, b: &Point2<f64>) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (p - (a + ab * t)).norm()
}

/// The signed distance of `p` to `polygon` posed at `pose` (negative inside).
fn polygon_sdf(polygon: &Polygon, pose: &Pose, p: &Point2<f64>) -> f64 {
    let v: Vec<Point2<f64>> = polygon
        .vertices()
        .iter()
        .map(|q| pose.transform_point(q))
        .collect();
    let n = v.len();
    let mut inside = false;
    let mut distance = f64::INFINITY;
    for j in 0..n {
        let (a, b) = (v[j], v[(j + 1) % n]);
        distance = distance.min(segment_distance(p, &a, &b));
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    if inside {
        -distance
    } else {
        distance
    }
}

/// Checks `solution`'s effector poses and path lengths against every constraint of `problem`
/// (the surfaces are recomputed from the poses, not read from the solution).
pub fn check(problem: &ContactProblem, solution: &ContactSolution) -> Exact {
    let n_t = problem.num_intervals();
    let n_c = problem.num_contacts();
    let e: &[Pose] = &solution.effector;
    let frame = |i: usize, k: usize| -> (Point2<f64>, Vector2<f64>) {
        let step = &problem.steps[k];
        let c = &step.contacts[i];
        let w = step.pose.transform_point(&c.point_o);
        let d = step.pose.transform_vector(&c.tangent_o);
        (
            e[k].inverse_transform_point(&w),
            e[k].inverse_transform_vector(&(d / d.norm())),
        )
    };
    let mut x = Exact::default();
    for k in 1..=n_t {
        for i in 0..n_c {
            let ((p0, d0), (p1, d1)) = (frame(i, k - 1), frame(i, k));
            let s = solution.path_length[i][k - 1];
            // Eq. (2.1).
            x.continuity = x.continuity.max((p1 - p0 - 0.5 * s * (d0 + d1)).norm());
        }
    }
    for k in 0..=n_t {
        for i in 0..n_c {
            let p = frame(i, k).0;
            for j in (0..=n_t).filter(|&j| j != k) {
                // Eq. (2.2): the object at step j seen from the effector at step j.
                let rel = e[j].inverse().compose(&problem.steps[j].pose);
                let phi = polygon_sdf(&problem.steps[j].object, &rel, &p);
                x.non_penetration = x.non_penetration.max(-phi);
            }
            for ej in e {
                // Eq. (2.3d): the surface point carried by the effector at every step.
                let w = ej.transform_point(&p);
                for o in &problem.obstacles {
                    let phi = polygon_sdf(o, &Pose::identity(), &w);
                    x.obstacles = x.obstacles.max(-phi);
                }
            }
        }
    }
    let eff = &problem.effector;
    for k in 1..=n_t {
        let h = problem.steps[k].h;
        if let Some(v) = eff.max_speed {
            // Eq. (2.3e).
            let d = (e[k].translation() - e[k - 1].translation()).norm();
            x.rates = x.rates.max(d - h * v);
        }
        if let Some(w) = eff.max_turn_rate {
            // Eq. (2.3f).
            x.rates = x.rates.max((e[k].theta - e[k - 1].theta).abs() - h * w);
        }
    }
    let start = eff.start.to_array();
    for (k, pose) in solution.effector.iter().enumerate() {
        let pose = pose.to_array();
        for c in 0..3 {
            if !eff.dofs.allows(c) || (k == 0 && eff.fix_start) {
                x.fixed_dofs = x.fixed_dofs.max((pose[c] - start[c]).abs());
            }
        }
    }
    x
}
