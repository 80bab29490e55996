//! Problems built in code for the render and export tests (a folder, so that cargo does not
//! build it as a test target of its own).
#![allow(dead_code)]

pub mod raster;

use std::sync::Arc;

use effopt::contact::{Contact, ContactProblem, DofSet, EffectorSpec, SolverSpec, Step};
use effopt::geometry::{Polygon, Pose};
use effopt::grasp::problem::{
    DesignObject, EdgeContact, GraspObject, GraspProblem, GripperCost, Jaw,
};
use effopt::render::{ContactMotion, GraspDesign, ObjectGrasp};
use nalgebra::{Point2, Vector2};

pub fn pts(v: &[[f64; 2]]) -> Vec<Point2<f64>> {
    v.iter().map(|p| Point2::new(p[0], p[1])).collect()
}

pub fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Point2<f64>> {
    pts(&[[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
}

fn spec(dofs: DofSet, start: Pose) -> EffectorSpec {
    EffectorSpec {
        dofs,
        start,
        fix_start: true,
        max_speed: None,
        max_turn_rate: None,
    }
}

/// Cam angle at step k.
pub fn cam_theta(k: usize) -> f64 {
    0.3 + 0.15 * k as f64
}

/// A cam-like problem: the effector (a disk of radius 1 centred at (0.5, 0) in E) rotates about
/// the world origin by `cam_theta(k)`; a wall (the object, [0, 0.5] x [-2, 2] in its frame)
/// translates so that its left face stays tangent to the disk. The contact is the disk's
/// rightmost point; the solution is feasible by construction (the disk is convex, each wall is
/// beyond a supporting line). A grey obstacle stands to the right.
pub fn cam() -> (ContactProblem, ContactMotion) {
    let wall = Arc::new(Polygon::new(rect(0.0, -2.0, 0.5, 2.0)).unwrap());
    let n = 7;
    let steps = (0..n)
        .map(|k| {
            let th = cam_theta(k);
            Step {
                object: wall.clone(),
                pose: Pose::new(0.5 * th.cos() + 1.0, 0.0, 0.0),
                h: 1.0,
                contacts: vec![Contact {
                    point_o: Point2::new(0.0, 0.5 * th.sin()),
                    tangent_o: Vector2::new(0.0, 1.0),
                }],
            }
        })
        .collect();
    let problem = ContactProblem {
        name: Some("cam-like rotating wall".to_string()),
        effector: spec(
            DofSet {
                x: false,
                y: false,
                theta: true,
            },
            Pose::new(0.0, 0.0, cam_theta(0)),
        ),
        steps,
        obstacles: vec![Polygon::new(rect(2.2, -3.0, 2.6, 3.0)).unwrap()],
        cost: Vec::new(),
        solver: SolverSpec::default(),
    };
    let effector = (0..n).map(|k| Pose::new(0.0, 0.0, cam_theta(k))).collect();
    let motion = ContactMotion::from_effector(&problem, effector).unwrap();
    (problem, motion)
}

/// The square slide (thesis Fig. 2-6a): a stationary unit square; contact 0 slides along the
/// bottom edge from the bottom-right to the bottom-left corner, contact 1 up the left edge from
/// the bottom-left to the top-left corner. The effector stays still at a non-identity pose (an
/// L-shaped effector solves it, Sec. 2.5.2).
pub fn square_slide() -> (ContactProblem, ContactMotion) {
    let square = Arc::new(Polygon::new(rect(0.0, 0.0, 1.0, 1.0)).unwrap());
    let n = 5;
    let steps = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            Step {
                object: square.clone(),
                pose: Pose::identity(),
                h: 1.0,
                contacts: vec![
                    Contact {
                        point_o: Point2::new(1.0 - s, 0.0),
                        tangent_o: Vector2::new(-1.0, 0.0),
                    },
                    Contact {
                        point_o: Point2::new(0.0, s),
                        tangent_o: Vector2::new(0.0, 1.0),
                    },
                ],
            }
        })
        .collect();
    let e = Pose::new(0.2, -0.1, 0.1);
    let problem = ContactProblem {
        name: Some("square slide".to_string()),
        effector: spec(DofSet::ALL, e),
        steps,
        obstacles: Vec::new(),
        cost: Vec::new(),
        solver: SolverSpec::default(),
    };
    let motion = ContactMotion::from_effector(&problem, vec![e; n]).unwrap();
    (problem, motion)
}

fn grasp_object(
    vertices: Vec<Point2<f64>>,
    contacts: Vec<EdgeContact>,
    pose: Pose,
) -> DesignObject {
    let t_given = vec![true; contacts.len()];
    DesignObject {
        object: GraspObject {
            polygon: Polygon::new(vertices.clone()).unwrap(),
            vertices_as_written: vertices,
            contacts,
        },
        pose,
        t_given,
        auto: None,
    }
}

/// Jaw plates: jaw 0 is [-0.3, 0] x [-0.8, 0.8] in its frame, jaw 1 is [0, 0.3] x [-0.8, 0.8].
pub fn jaws() -> [Vec<Point2<f64>>; 2] {
    [rect(-0.3, -0.8, 0.0, 0.8), rect(0.0, -0.8, 0.3, 0.8)]
}

/// Two objects (a unit square at the origin, a 1.6 x 0.6 bar at (3, 0) turned by 0.3) each held
/// between flat jaws at their left and right edges.
pub fn two_object_grasp() -> (GraspProblem, GraspDesign) {
    let c = |edge, jaw| EdgeContact { edge, t: 0.5, jaw };
    let square = grasp_object(
        rect(-0.5, -0.5, 0.5, 0.5),
        vec![c(3, Jaw::Zero), c(1, Jaw::One)],
        Pose::identity(),
    );
    let bar_pose = Pose::new(3.0, 0.0, 0.3);
    let bar = grasp_object(
        rect(-0.8, -0.3, 0.8, 0.3),
        vec![c(3, Jaw::Zero), c(1, Jaw::One)],
        bar_pose,
    );
    let problem = GraspProblem {
        name: Some("two-object grasp".to_string()),
        friction: 0.3,
        preload: 1.0,
        torque_robust: false,
        wrench: [0.0; 3],
        cost: GripperCost::Compact,
        cost_weight: 1.0,
        restarts: 1,
        keep: 1,
        seed: 1,
        margin: 0.0,
        objects: vec![square, bar],
    };
    let design = GraspDesign {
        cost: Some(0.25),
        grasps: vec![
            ObjectGrasp {
                effector: Pose::identity(),
                opening: 1.0,
                t: vec![0.5, 0.5],
            },
            ObjectGrasp {
                effector: bar_pose,
                opening: 1.6,
                t: vec![0.5, 0.5],
            },
        ],
        jaws: jaws(),
    };
    (problem, design)
}

/// A long bar pinched between two contacts, one on its top face and one on its bottom face,
/// the effector still: the bar separates the two surfaces, so the profile needs the block
/// fallback (a sleeve round the bar).
pub fn bar_pinch() -> (ContactProblem, ContactMotion) {
    let bar = Arc::new(Polygon::new(rect(-2.0, 0.0, 2.0, 0.2)).unwrap());
    let n = 3;
    let steps = (0..n)
        .map(|k| {
            let x = -0.2 + 0.2 * k as f64;
            Step {
                object: bar.clone(),
                pose: Pose::identity(),
                h: 1.0,
                contacts: vec![
                    Contact {
                        point_o: Point2::new(x, 0.2),
                        tangent_o: Vector2::new(1.0, 0.0),
                    },
                    Contact {
                        point_o: Point2::new(-x, 0.0),
                        tangent_o: Vector2::new(1.0, 0.0),
                    },
                ],
            }
        })
        .collect();
    let problem = ContactProblem {
        name: Some("bar pinch".to_string()),
        effector: spec(DofSet::ALL, Pose::identity()),
        steps,
        obstacles: Vec::new(),
        cost: Vec::new(),
        solver: SolverSpec::default(),
    };
    let motion = ContactMotion::from_effector(&problem, vec![Pose::identity(); n]).unwrap();
    (problem, motion)
}
