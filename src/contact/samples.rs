//! Small contact problems built in code: used by the tests, the benchmarks and the embedding
//! example, and a template for building problems without a file.
//!
//! - [`cam`]: the rock-climbing cam of Sec. 2.5.1 (`N_d = N_c = 1`), with its analytic
//!   solution [`cam_exact_theta`] and the thesis's error measure [`cam_error`]; the same
//!   problem as problems/cam.toml (`cam(10)`) and problems/cam-20/40/80.toml (one convention,
//!   tested in tests/examples_source.rs);
//! - [`square_slide`]: Sec. 2.5.2's square (`N_d = 3`, `N_c = 2`, cost `J_d`);
//! - [`scoop_slide`]: a screwdriver-like bar whose two contact tangents become parallel
//!   half-way (Sec. 2.5.5's degenerate phase: the reduced parameterization switches its free
//!   variable from theta to `s_0` there);
//! - [`pickup`]: a 24-gon disk lifted by a finger that pivots and moves vertically (Sec. 2.5.3),
//!   with the table as an obstacle and cost `J_y`.

use std::f64::consts::PI;
use std::sync::Arc;

use nalgebra::{Point2, Vector2};

use crate::contact::problem::{
    Contact, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, SolverSpec, Step,
};
use crate::geometry::{Polygon, Pose};

/// The cam's contact angle (radians, 15 degrees): the angle between the horizontal and the
/// line from the pivot to the contact point, which lies below the pivot.
pub const CAM_ALPHA: f64 = PI / 12.0;
/// The wall's face starts at `x = CAM_X0` ...
pub const CAM_X0: f64 = 1.0;
/// ... and ends at `x = CAM_X1` (the wall's horizontal travel is `CAM_X1 - CAM_X0`).
pub const CAM_X1: f64 = 1.6;

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
    Polygon::new(vec![
        Point2::new(x0, y0),
        Point2::new(x1, y0),
        Point2::new(x1, y1),
        Point2::new(x0, y1),
    ])
    .expect("a rectangle is a simple polygon")
}

/// A regular `n`-gon of circumradius `r` centred at the origin, vertex 0 on the +x axis.
pub(crate) fn regular_polygon(n: usize, r: f64) -> Polygon {
    Polygon::new(
        (0..n)
            .map(|j| {
                let a = 2.0 * PI * j as f64 / n as f64;
                Point2::new(r * a.cos(), r * a.sin())
            })
            .collect(),
    )
    .expect("a regular polygon is simple")
}

/// The wall's face position at step `k` of `n_t`.
pub(crate) fn cam_wall_x(k: usize, n_t: usize) -> f64 {
    CAM_X0 + (CAM_X1 - CAM_X0) * k as f64 / n_t as f64
}

/// The rock-climbing cam: the effector pivots about the world origin (theta only) and must
/// touch a vertical wall (the rectangle `[0, 0.5] x [-1, 1]` in its own frame, its left side
/// the contact edge), translating to the right from `x = CAM_X0` to `CAM_X1` in steps of
/// `h = 1`, at the constant contact angle [`CAM_ALPHA`] below the pivot's horizontal: the
/// contact is `(0, -x tan(alpha))` on the wall, tangent `(0, -1)` (down the wall).
///
/// The exact solution (problems/README.md): the contact point in the effector frame has
/// radius `r = x / cos(alpha)` and polar angle `-alpha - theta`; tangency to the wall gives
/// `dr/dphi = -r tan(alpha)`, a logarithmic spiral, and `theta(x) = ln(x / CAM_X0) /
/// tan(alpha)` (see [`cam_exact_theta`]).
pub fn cam(n_t: usize) -> ContactProblem {
    let wall = Arc::new(rect(0.0, -1.0, 0.5, 1.0));
    let steps = (0..=n_t)
        .map(|k| {
            let x = cam_wall_x(k, n_t);
            Step {
                object: wall.clone(),
                pose: Pose::new(x, 0.0, 0.0),
                h: 1.0,
                contacts: vec![Contact {
                    point_o: Point2::new(0.0, -x * CAM_ALPHA.tan()),
                    tangent_o: Vector2::new(0.0, -1.0),
                }],
            }
        })
        .collect();
    ContactProblem {
        name: Some("rock-climbing cam".into()),
        effector: EffectorSpec {
            dofs: DofSet {
                x: false,
                y: false,
                theta: true,
            },
            start: Pose::identity(),
            fix_start: true,
            max_speed: None,
            max_turn_rate: None,
        },
        steps,
        obstacles: vec![],
        cost: vec![],
        solver: SolverSpec::default(),
    }
}

/// The analytic effector angle of the cam when the wall's face is at `x`.
pub fn cam_exact_theta(x: f64) -> f64 {
    (x / CAM_X0).ln() / CAM_ALPHA.tan()
}

/// The thesis's error of a cam solution (Fig. 2-5): the mean distance between the solution's
/// effector-frame contact points and the analytic spiral's at the same wall positions, divided
/// by the wall's horizontal travel. Both points lie at radius `r[k]`, so their distance is
/// `2 r[k] |sin((theta[k] - theta_exact[k]) / 2)|`.
pub fn cam_error(theta: &[f64]) -> f64 {
    let n_t = theta.len() - 1;
    let total: f64 = theta
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            let x = cam_wall_x(k, n_t);
            let r = x / CAM_ALPHA.cos();
            2.0 * r * ((t - cam_exact_theta(x)) / 2.0).sin().abs()
        })
        .sum();
    total / (n_t + 1) as f64 / (CAM_X1 - CAM_X0)
}

/// Sec. 2.5.2's square slide: a stationary unit square; contact 0 slides along the bottom edge
/// from the bottom-right corner to the bottom-left one, contact 1 from the bottom-left corner up
/// the left edge to the top-left one. All DOFs, start fixed at the origin, cost `J_d`, rate
/// limits of 2 (speed) and 3 rad (turn) per unit time over a unit duration.
pub fn square_slide(n_t: usize) -> ContactProblem {
    let square = Arc::new(rect(0.0, 0.0, 1.0, 1.0));
    let steps = (0..=n_t)
        .map(|k| {
            let t = k as f64 / n_t as f64;
            Step {
                object: square.clone(),
                pose: Pose::identity(),
                h: 1.0 / n_t as f64,
                contacts: vec![
                    Contact {
                        point_o: Point2::new(1.0 - t, 0.0),
                        tangent_o: Vector2::new(-1.0, 0.0),
                    },
                    Contact {
                        point_o: Point2::new(0.0, t),
                        tangent_o: Vector2::new(0.0, 1.0),
                    },
                ],
            }
        })
        .collect();
    ContactProblem {
        name: Some("square slide".into()),
        effector: EffectorSpec {
            dofs: DofSet::ALL,
            start: Pose::identity(),
            fix_start: true,
            max_speed: Some(2.0),
            max_turn_rate: Some(3.0),
        },
        steps,
        obstacles: vec![],
        cost: vec![CostTerm {
            weight: 1.0,
            kind: CostKind::Proximity,
        }],
        solver: SolverSpec::default(),
    }
}

/// A screwdriver-like bar `[0, 2] x [0, 0.3]` lifted and turned; contact 0 slides along its
/// bottom face; contact 1 sits on the top-left corner with a tangent turning from up the left
/// face to along the top face for the first half, then slides along the top face, parallel to
/// contact 0's tangent (the degenerate phase of Sec. 2.5.5). All DOFs, cost `J_const`.
pub fn scoop_slide(n_t: usize) -> ContactProblem {
    let bar = Arc::new(rect(0.0, 0.0, 2.0, 0.3));
    let half = n_t / 2;
    let steps = (0..=n_t)
        .map(|k| {
            let t = k as f64 / n_t as f64;
            let (p1, d1) = if k <= half {
                let b = 0.5 * PI * (1.0 - k as f64 / half.max(1) as f64);
                (Point2::new(0.0, 0.3), Vector2::new(b.cos(), b.sin()))
            } else {
                let u = (k - half) as f64 / (n_t - half) as f64;
                (Point2::new(0.4 * u, 0.3), Vector2::new(1.0, 0.0))
            };
            Step {
                object: bar.clone(),
                pose: Pose::new(0.3 * t, 0.2 * t, 0.3 * t),
                h: 1.0 / n_t as f64,
                contacts: vec![
                    Contact {
                        point_o: Point2::new(0.1 + 0.5 * t, 0.0),
                        tangent_o: Vector2::new(1.0, 0.0),
                    },
                    Contact {
                        point_o: p1,
                        tangent_o: d1,
                    },
                ],
            }
        })
        .collect();
    ContactProblem {
        name: Some("scoop and slide".into()),
        effector: EffectorSpec {
            dofs: DofSet::ALL,
            start: Pose::identity(),
            fix_start: true,
            max_speed: None,
            max_turn_rate: None,
        },
        steps,
        obstacles: vec![],
        cost: vec![CostTerm {
            weight: 1.0,
            kind: CostKind::Constant,
        }],
        solver: SolverSpec::default(),
    }
}

/// A 24-gon disk of radius 1 resting on a table (`y <= -1`) is lifted by 0.6 and moved right by
/// 0.2; the finger pivots and translates vertically (theta and y), touches the disk at its
/// lower-left point (contact-invariant) and pivots about `(-1.6, 0)` initially. Obstacles: the
/// table. Cost `J_y` (vertical motion).
pub fn pickup(n_t: usize) -> ContactProblem {
    let disk = Arc::new(regular_polygon(24, 1.0));
    // The lower-left contact at the mid-point of the edge from vertex 15 to 16 (polar angle
    // 232.5 degrees), tangent along that edge.
    let (a, b) = disk.edge(15);
    let point = Point2::from((a.coords + b.coords) / 2.0);
    let tangent = (b - a).normalize();
    let steps = (0..=n_t)
        .map(|k| {
            let t = k as f64 / n_t as f64;
            Step {
                object: disk.clone(),
                pose: Pose::new(0.2 * t, 0.6 * t, 0.0),
                h: 1.0 / n_t as f64,
                contacts: vec![Contact {
                    point_o: point,
                    tangent_o: tangent,
                }],
            }
        })
        .collect();
    ContactProblem {
        name: Some("pickup".into()),
        effector: EffectorSpec {
            dofs: DofSet {
                x: false,
                y: true,
                theta: true,
            },
            start: Pose::new(-1.6, 0.0, 0.0),
            fix_start: true,
            max_speed: Some(3.0),
            max_turn_rate: Some(4.0),
        },
        steps,
        obstacles: vec![rect(-4.0, -3.0, 4.0, -1.0)],
        cost: vec![CostTerm {
            weight: 1.0,
            kind: CostKind::Motion {
                direction: Vector2::new(0.0, 1.0),
            },
        }],
        solver: SolverSpec::default(),
    }
}
