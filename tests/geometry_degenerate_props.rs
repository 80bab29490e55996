//! Property tests of the composite's exact signed distance on generated DEGENERATE layouts
//! against the exact brute-force reference (`geometry_support::exact`): coincident members,
//! members translated along one of their edges (collinear overlapping edges), members touching
//! at a vertex or with a vertex on another's edge, rotated copies about a shared vertex, copies
//! turned half a turn about an edge midpoint (abutting along a whole edge), and the effector
//! rigidly following the object (snapshots identical up to the rounding of pose compositions),
//! each mixed with generic members. Query points include every vertex, points exactly on edges
//! and points a hair off them. Tolerance `1e-9` of the layout's size.

mod geometry_support;

use effopt::geometry::composite::{Composite, Member};
use effopt::geometry::{Polygon, Pose};
use geometry_support::exact::ExactUnion;
use geometry_support::world_vertices;
use nalgebra::{Point2, Vector2};
use proptest::prelude::*;
use std::f64::consts::PI;
use std::sync::Arc;

/// A star-shaped polygon (convex or not) or a rectangle.
fn shape_strategy() -> impl Strategy<Value = Polygon> {
    let star = (3usize..9)
        .prop_flat_map(|n| {
            (
                proptest::collection::vec(0.3f64..1.5, n),
                proptest::collection::vec(-0.4f64..0.4, n),
            )
        })
        .prop_map(|(r, j)| {
            let n = r.len();
            let v = (0..n)
                .map(|i| {
                    let a = 2.0 * PI * (i as f64 + j[i]) / n as f64;
                    Point2::new(r[i] * a.cos(), r[i] * a.sin())
                })
                .collect();
            Polygon::new(v).expect("star polygon")
        });
    let rect = (0.2f64..2.0, 0.2f64..2.0, -1.0f64..1.0, -1.0f64..1.0).prop_map(|(w, h, x, y)| {
        Polygon::new(vec![
            Point2::new(x, y),
            Point2::new(x + w, y),
            Point2::new(x + w, y + h),
            Point2::new(x, y + h),
        ])
        .expect("rectangle")
    });
    prop_oneof![star, rect]
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (-2.0f64..2.0, -2.0f64..2.0, -PI..PI).prop_map(|(x, y, t)| Pose::new(x, y, t))
}

/// `pose` turned by `angle` about the world point `w`.
fn turned_about(pose: &Pose, w: &Point2<f64>, angle: f64) -> Pose {
    let (s, c) = angle.sin_cos();
    let t = pose.translation() - w.coords;
    let t = Vector2::new(c * t.x - s * t.y, s * t.x + c * t.y) + w.coords;
    Pose::new(t.x, t.y, pose.theta + angle)
}

/// A degenerate layout of `poly`: the poses of its copies.
#[derive(Clone, Debug)]
enum Layout {
    /// `copies` members at one pose.
    Coincident { copies: usize },
    /// Members translated by `step` times edge `edge`'s vector, one after another.
    Slide {
        copies: usize,
        edge: usize,
        step: f64,
    },
    /// A copy turned by `angle` whose vertex `theirs` sits on vertex `ours` of the first.
    VertexOnVertex {
        ours: usize,
        theirs: usize,
        angle: f64,
    },
    /// A copy turned by `angle` whose vertex `theirs` sits on edge `edge` of the first, at `t`.
    VertexOnEdge {
        edge: usize,
        t: f64,
        theirs: usize,
        angle: f64,
    },
    /// Copies turned by `step` one after another about vertex `vertex`.
    Fan {
        copies: usize,
        vertex: usize,
        step: f64,
    },
    /// A copy turned half a turn about the midpoint of edge `edge`: abutting along it.
    Mirror { edge: usize },
    /// The effector rigidly following the object: snapshot `k` is `E[k]^-1 O[k]` with
    /// `E[k] = O[k] X`, identical up to rounding.
    Follow { objects: Vec<Pose>, grip: Pose },
}

fn layout_strategy() -> impl Strategy<Value = Layout> {
    let step = prop_oneof![
        Just(PI / 2.0),
        Just(PI / 3.0),
        Just(PI / 4.0),
        Just(PI),
        0.2f64..2.5
    ];
    prop_oneof![
        (2usize..6).prop_map(|copies| Layout::Coincident { copies }),
        (
            2usize..6,
            0usize..8,
            prop_oneof![Just(0.5), Just(1.0), 0.05f64..1.5]
        )
            .prop_map(|(copies, edge, step)| Layout::Slide { copies, edge, step }),
        (
            0usize..8,
            0usize..8,
            prop_oneof![Just(PI / 2.0), Just(0.0), -PI..PI]
        )
            .prop_map(|(ours, theirs, angle)| Layout::VertexOnVertex {
                ours,
                theirs,
                angle
            }),
        (0usize..8, 0.1f64..0.9, 0usize..8, -PI..PI).prop_map(|(edge, t, theirs, angle)| {
            Layout::VertexOnEdge {
                edge,
                t,
                theirs,
                angle,
            }
        }),
        (2usize..6, 0usize..8, step).prop_map(|(copies, vertex, step)| Layout::Fan {
            copies,
            vertex,
            step
        }),
        (0usize..8).prop_map(|edge| Layout::Mirror { edge }),
        (
            proptest::collection::vec(pose_strategy(), 2..6),
            pose_strategy()
        )
            .prop_map(|(objects, grip)| Layout::Follow { objects, grip }),
    ]
}

fn layout_poses(poly: &Polygon, base: &Pose, layout: &Layout) -> Vec<Pose> {
    let v = poly.vertices();
    let n = v.len();
    let world = |p: &Pose, i: usize| p.transform_point(&v[i % n]);
    match layout {
        Layout::Coincident { copies } => vec![*base; *copies],
        Layout::Slide { copies, edge, step } => {
            let u = world(base, edge + 1) - world(base, *edge);
            (0..*copies)
                .map(|k| {
                    let t = base.translation() + u * (*step * k as f64);
                    Pose::new(t.x, t.y, base.theta)
                })
                .collect()
        }
        Layout::VertexOnVertex {
            ours,
            theirs,
            angle,
        } => vec![
            *base,
            placed(poly, *theirs, &world(base, *ours), base.theta + angle),
        ],
        Layout::VertexOnEdge {
            edge,
            t,
            theirs,
            angle,
        } => {
            let (a, b) = (world(base, *edge), world(base, edge + 1));
            let w = a + (b - a) * *t;
            vec![*base, placed(poly, *theirs, &w, base.theta + angle)]
        }
        Layout::Fan {
            copies,
            vertex,
            step,
        } => {
            let w = world(base, *vertex);
            (0..*copies)
                .map(|k| turned_about(base, &w, step * k as f64))
                .collect()
        }
        Layout::Mirror { edge } => {
            let (a, b) = (world(base, *edge), world(base, edge + 1));
            let m = Point2::from((a.coords + b.coords) * 0.5);
            vec![*base, turned_about(base, &m, PI)]
        }
        Layout::Follow { objects, grip } => objects
            .iter()
            .map(|o| o.compose(grip).inverse().compose(o))
            .collect(),
    }
}

/// The pose at angle `theta` that puts vertex `i` of `poly` at `w`.
fn placed(poly: &Polygon, i: usize, w: &Point2<f64>, theta: f64) -> Pose {
    let v = poly.vertices()[i % poly.len()];
    let (s, c) = theta.sin_cos();
    Pose::new(w.x - (c * v.x - s * v.y), w.y - (s * v.x + c * v.y), theta)
}

/// Every vertex, points exactly on every edge (its midpoint and at `t`), points `1e-6` of the
/// size either side of them, and the `extra` points.
fn query_points(c: &Composite, t: f64, extra: &[(f64, f64)]) -> Vec<Point2<f64>> {
    let mut pts = Vec::new();
    for m in c.members() {
        let w = world_vertices(m);
        let n = w.len();
        for i in 0..n {
            let (a, b) = (w[i], w[(i + 1) % n]);
            let off = Vector2::new(b.y - a.y, a.x - b.x).normalize() * 1e-6;
            pts.push(a);
            for s in [0.5, t] {
                let q = a + (b - a) * s;
                pts.extend([q, q + off, q - off]);
            }
        }
    }
    pts.extend(extra.iter().map(|&(x, y)| Point2::new(x, y)));
    pts
}

/// Checks `c` against the reference at every query point, leaving out `exclude`.
fn check(c: &Composite, exclude: Option<usize>, pts: &[Point2<f64>]) -> Result<(), TestCaseError> {
    let reference = ExactUnion::new(c, exclude);
    let tol = 1e-9 * reference.size.max(1.0);
    for p in pts {
        let q = c.signed_distance(p, exclude);
        let r = reference.signed_distance(p);
        if reference.loops.is_empty() {
            prop_assert!(!q.is_finite());
            continue;
        }
        prop_assert!(
            (q.distance - r).abs() <= tol,
            "phi({:?}) leaving out {:?} = {}, reference {}",
            p,
            exclude,
            q.distance,
            r
        );
        let m = c.member(q.member);
        prop_assert!(Some(m.owner) != exclude);
        let w = m.pose.transform_point(&q.closest_local);
        prop_assert!(((w - p).norm() - q.distance.abs()).abs() <= tol);
        let g = q.gradient_point();
        prop_assert!((g.norm() - 1.0).abs() <= 1e-9);
        // Off the boundary, where the reference is differentiable (two central differences
        // agree and are unit: not on a ridge), the gradient is its gradient.
        if r.abs() <= 1e-5 * reference.size {
            continue;
        }
        let fd = |h: f64| {
            let dx = reference.signed_distance(&(p + Vector2::new(h, 0.0)))
                - reference.signed_distance(&(p - Vector2::new(h, 0.0)));
            let dy = reference.signed_distance(&(p + Vector2::new(0.0, h)))
                - reference.signed_distance(&(p - Vector2::new(0.0, h)));
            Vector2::new(dx, dy) / (2.0 * h)
        };
        let (g1, g2) = (fd(1e-7), fd(2e-7));
        if (g1 - g2).norm() < 1e-5 && (g1.norm() - 1.0).abs() < 1e-5 {
            prop_assert!(
                (g - g1).norm() < 1e-4,
                "gradient {:?} at {:?}, reference {:?}",
                g,
                p,
                g1
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn exact_on_degenerate_layouts(
        shape in shape_strategy(),
        base in pose_strategy(),
        layout in layout_strategy(),
        generic in proptest::collection::vec(pose_strategy(), 0..3),
        owners in proptest::collection::vec(0usize..4, 12),
        exclude in proptest::option::of(0usize..4),
        t in 0.05f64..0.95,
        extra in proptest::collection::vec((-4.0f64..4.0, -4.0f64..4.0), 12),
    ) {
        let poly = Arc::new(shape);
        let poses: Vec<Pose> = layout_poses(&poly, &base, &layout).into_iter().chain(generic).collect();
        let c = Composite::new(
            poses.iter().enumerate().map(|(k, &pose)| Member {
                polygon: poly.clone(),
                pose,
                owner: owners[k % owners.len()],
            }).collect(),
        );
        let pts = query_points(&c, t, &extra);
        check(&c, None, &pts)?;
        check(&c, exclude, &pts)?;
    }

    /// The default initial guess of a 3-DOF contact problem: the effector rigidly following
    /// the object, every snapshot the same in the effector's frame up to rounding, each its own
    /// owner (queries leave out their own snapshot, as in Eq. (2.2)).
    #[test]
    fn exact_when_the_effector_follows_the_object(
        shape in shape_strategy(),
        objects in proptest::collection::vec(pose_strategy(), 2..12),
        grip in pose_strategy(),
        t in 0.05f64..0.95,
    ) {
        let poly = Arc::new(shape);
        let poses = layout_poses(&poly, &Pose::identity(), &Layout::Follow { objects, grip });
        let c = Composite::new(
            poses.iter().enumerate().map(|(k, &pose)| Member {
                polygon: poly.clone(),
                pose,
                owner: k,
            }).collect(),
        );
        let pts = query_points(&c, t, &[]);
        for k in 0..c.len() {
            check(&c, Some(k), &pts)?;
        }
        // Every point on the shared outline is on the boundary of the others' union.
        for m in c.members() {
            for v in world_vertices(m) {
                for k in 0..c.len() {
                    prop_assert!(c.signed_distance(&v, Some(k)).distance.abs() <= 1e-9);
                }
            }
        }
    }
}
