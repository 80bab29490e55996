//! One Monte Carlo sample of a gripper design: perturb, close each jaw on each object, match
//! the contacts made against the planned ones, and evaluate the grasp QP on them.
//!
//! Everything here is in the problem's internal units ([`crate::grasp::scale`]); the noise
//! magnitudes are fractions of sizes, so they do not depend on units.

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::closing::{close_jaw, Closing, Feature};
use super::{FailureMode, Perturbation, Tolerances};
use crate::geometry::{Polygon, Pose};
use crate::grasp::problem::{EdgeContact, GraspObject, Jaw};
use crate::grasp::qp::{GraspQp, Preload, QpSettings};

/// The random generator of sample `index` for seed `seed`: the same numbers whatever thread
/// draws them.
pub fn sample_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&(index as u64).to_le_bytes());
    bytes[16..24].copy_from_slice(b"effoptRb");
    ChaCha8Rng::from_seed(bytes)
}

pub use crate::stats::normal;

/// One object of the design, prepared once (internal units).
#[derive(Debug, Clone)]
pub struct PlannedObject {
    /// The object with its contacts (`t` are the design's).
    pub object: GraspObject,
    /// The object's pose in the effector frame, `E^-1 O`.
    pub in_effector: Pose,
    /// The jaw opening `gamma`.
    pub opening: f64,
    /// The object's size (its bounding-box diagonal).
    pub size: f64,
}

/// The design, prepared once (internal units).
#[derive(Debug, Clone)]
pub struct Planned {
    /// Per object.
    pub objects: Vec<PlannedObject>,
    /// The two jaw polygons, each in its own frame.
    pub jaws: [Vec<Point2<f64>>; 2],
    /// The objects' size ([`crate::grasp::jaws::object_size`]): the jaw noise scale.
    pub size: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Preload.
    pub preload: f64,
    /// The external wrench (object frame).
    pub wrench: [f64; 3],
    /// Problem (3.5) at `+-` unit torque instead of (3.1).
    pub torque_robust: bool,
}

/// What happened to one object in one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectOutcome {
    /// Success, or the failure mode.
    pub mode: FailureMode,
    /// The grasp quality on the contacts made (internal units), when the planned contacts
    /// were made and the QP has a solution.
    pub quality: Option<f64>,
    /// Per jaw, the first touching point in the (perturbed) object's frame; `None` when the
    /// jaw passed the object.
    pub first_touch: [Option<[f64; 2]>; 2],
    /// Contact regions made that match no planned contact (beside the planned ones).
    pub extra_contacts: u32,
}

/// A planned contact found among the contacts made: its point and, when it is the jaw's,
/// its normal (closing frame; `None`: the edge's own), and its region.
struct Match {
    point: Point2<f64>,
    normal: Option<Vector2<f64>>,
    touch: usize,
}

/// A made contact, object frame, for the QP.
struct Made {
    point: Point2<f64>,
    normal: Vector2<f64>,
    jaw: Jaw,
}

/// Runs sample `index` on every object.
pub fn run_sample(
    planned: &Planned,
    perturbation: &Perturbation,
    tol: &Tolerances,
    qp: &QpSettings,
    seed: u64,
    index: usize,
) -> Vec<ObjectOutcome> {
    let mut rng = sample_rng(seed, index);
    // One gripper per sample: the jaw noise is shared by all objects.
    let jaws: [Vec<Point2<f64>>; 2] = std::array::from_fn(|j| {
        planned.jaws[j]
            .iter()
            .map(|v| {
                let s = perturbation.jaw_shape * planned.size;
                Point2::new(v.x + s * normal(&mut rng), v.y + s * normal(&mut rng))
            })
            .collect()
    });
    planned
        .objects
        .iter()
        .map(|o| run_object(planned, o, &jaws, perturbation, tol, qp, &mut rng))
        .collect()
}

/// The object's vertices (as written) with independent normal noise, redrawn while the
/// polygon is not simple (up to 20 times; then the nominal shape).
fn perturbed_object(o: &PlannedObject, sigma: f64, rng: &mut ChaCha8Rng) -> GraspObject {
    for _ in 0..20 {
        let v: Vec<Point2<f64>> = o
            .object
            .vertices_as_written
            .iter()
            .map(|p| Point2::new(p.x + sigma * normal(rng), p.y + sigma * normal(rng)))
            .collect();
        if let Ok(polygon) = Polygon::new(v.clone()) {
            return GraspObject {
                polygon,
                vertices_as_written: v,
                contacts: o.object.contacts.clone(),
            };
        }
    }
    o.object.clone()
}

fn run_object(
    planned: &Planned,
    o: &PlannedObject,
    jaws: &[Vec<Point2<f64>>; 2],
    p: &Perturbation,
    tol: &Tolerances,
    qp: &QpSettings,
    rng: &mut ChaCha8Rng,
) -> ObjectOutcome {
    let object = perturbed_object(o, p.shape * o.size, rng);
    let dx = p.position * o.size * normal(rng);
    let dy = p.position * o.size * normal(rng);
    let dtheta = p.rotation * normal(rng);
    let dopen = p.opening * o.size * normal(rng);
    let in_effector = Pose::new(
        o.in_effector.x + dx,
        o.in_effector.y + dy,
        o.in_effector.theta + dtheta,
    );
    let gap = tol.gap * o.size;
    let eps = 1e-9 * o.size;
    let mut outcome = ObjectOutcome {
        mode: FailureMode::Success,
        quality: None,
        first_touch: [None, None],
        extra_contacts: 0,
    };
    let mut made: Vec<Option<Made>> = (0..object.contacts.len()).map(|_| None).collect();
    let mut penetration = false;
    let mut unplanned = false;
    for jaw in [Jaw::Zero, Jaw::One] {
        let j = jaw.index();
        let s = jaw.closing_sign();
        // The object in the jaw's frame: E_j^-1 E (E^-1 O) with E_j = E moved -s gamma/2.
        let in_jaw = Pose::new(s * 0.5 * o.opening, 0.0, 0.0).compose(&in_effector);
        let to_closing = |q: Point2<f64>| Point2::new(s * q.x, q.y);
        let object_cf: Vec<Point2<f64>> = object
            .vertices_as_written
            .iter()
            .map(|v| to_closing(in_jaw.transform_point(v)))
            .collect();
        let jaw_cf: Vec<Point2<f64>> = jaws[j].iter().map(|v| to_closing(*v)).collect();
        let Some(closing) = close_jaw(&object_cf, &jaw_cf, gap, eps) else {
            continue;
        };
        let ft = in_jaw.inverse_transform_point(&to_closing(closing.first_touch));
        outcome.first_touch[j] = Some([ft.x, ft.y]);
        // The approach: the jaw starts `clearance` (plus half the opening error) behind its
        // planned place; an object reaching behind that start collides on the way in.
        let start = tol.clearance * o.size + 0.5 * dopen;
        if closing.travel < -start {
            penetration = true;
        }
        let mut used = vec![false; closing.touches.len()];
        for (i, c) in object.contacts.iter().enumerate() {
            if c.jaw != jaw {
                continue;
            }
            if let Some(m) = match_contact(&object, i, &closing, &object_cf, tol, o) {
                used[m.touch] = true;
                // Back to the object frame: closing -> jaw (mirror) -> object.
                let normal = match m.normal {
                    Some(n) => in_jaw.inverse_transform_vector(&Vector2::new(s * n.x, n.y)),
                    None => object.inward_normal(c.edge),
                };
                made[i] = Some(Made {
                    point: in_jaw.inverse_transform_point(&to_closing(m.point)),
                    normal,
                    jaw,
                });
            }
        }
        let extra = used.iter().filter(|u| !**u).count();
        outcome.extra_contacts += extra as u32;
        unplanned |= extra > 0;
    }
    let all_made = made.iter().all(Option::is_some);
    outcome.mode = if penetration {
        FailureMode::Penetration
    } else if !all_made && unplanned {
        FailureMode::WrongContact
    } else if !all_made {
        FailureMode::ContactMissed
    } else {
        let contacts: Vec<Made> = made.into_iter().flatten().collect();
        outcome.quality = quality(planned, &contacts, -in_effector.theta, qp);
        if outcome.quality.is_some() {
            FailureMode::Success
        } else {
            FailureMode::Unstable
        }
    };
    outcome
}

/// Whether planned contact `i` was made: some feature point of a contact region lies on its
/// (perturbed) edge within the gap tolerance, no further along it than the slide tolerance,
/// with a contact normal within the normal tolerance of the edge's (module docs of
/// [`super`]). Returns the point (closing frame), the contact normal when it is the jaw's
/// (closing frame; `None`: the edge's own), and the region.
fn match_contact(
    object: &GraspObject,
    i: usize,
    closing: &Closing,
    object_cf: &[Point2<f64>],
    tol: &Tolerances,
    o: &PlannedObject,
) -> Option<Match> {
    let c = &object.contacts[i];
    let n = object_cf.len();
    let e = c.edge % n;
    let (a, b) = (object_cf[e], object_cf[(e + 1) % n]);
    let d = b - a;
    let len = d.norm();
    if len == 0.0 {
        return None;
    }
    // The edge's normal in the closing frame (up to sign: compared by |cos|).
    let edge_normal = Vector2::new(-d.y, d.x) / len;
    let planned = a + d * o.object.contacts[i].t;
    let gap = tol.gap * o.size;
    let on_edge = |p: &Point2<f64>| -> Option<f64> {
        let t = ((p - a).dot(&d) / (len * len)).clamp(0.0, 1.0);
        let q = a + d * t;
        ((p - q).norm() <= gap && (t - o.object.contacts[i].t).abs() * len <= tol.slide * o.size)
            .then_some(t)
    };
    let aligned = |n: &Vector2<f64>| n.dot(&edge_normal).abs() >= tol.normal.cos();
    let mut best: Option<(Match, f64)> = None;
    let mut consider = |p: Point2<f64>, n: Option<Vector2<f64>>, touch: usize| {
        if let Some(t) = on_edge(&p) {
            let slide = (t - o.object.contacts[i].t).abs();
            if best.as_ref().is_none_or(|(_, s)| slide < *s) {
                let point = a + d * t;
                best = Some((
                    Match {
                        point,
                        normal: n,
                        touch,
                    },
                    slide,
                ));
            }
        }
    };
    for cand in &closing.candidates {
        match cand.feature {
            Feature::ObjectEdge { edge } => {
                let (a2, b2) = (object_cf[edge % n], object_cf[(edge + 1) % n]);
                let d2 = (b2 - a2).normalize();
                let n2 = Vector2::new(-d2.y, d2.x);
                if edge % n == e || aligned(&n2) {
                    consider(cand.point, None, cand.touch);
                }
            }
            Feature::JawEdge { normal, .. } => {
                if aligned(&normal) {
                    consider(cand.point, Some(normal), cand.touch);
                }
            }
            Feature::Vertices { vertex } => {
                if vertex == e || vertex == (e + 1) % n {
                    consider(cand.point, None, cand.touch);
                }
            }
        }
    }
    // Line contacts: the planned height inside a parallel stretch on this edge.
    for strip in &closing.strips {
        if strip.edge % n == e {
            let y = planned.y.clamp(strip.y_lo, strip.y_hi);
            if d.y.abs() > 0.0 {
                let t = (y - a.y) / d.y;
                consider(a + d * t, None, strip.touch);
            }
        }
    }
    best.map(|(m, _)| m)
}

/// The grasp quality on the contacts made: Problem (3.1), or the sum of Problem (3.5) at
/// `+-` unit torque for torque-robust problems (as the design's own `quality`). `None` when
/// a QP has no solution.
fn quality(planned: &Planned, contacts: &[Made], theta: f64, qp: &QpSettings) -> Option<f64> {
    // Each contact becomes a unit edge through its point, along its tangent, so that the
    // edge's inward normal (left of the edge, the polygon being counter-clockwise) is the
    // contact normal; the QP sees exactly these points and normals.
    let mut vertices = Vec::with_capacity(2 * contacts.len());
    let mut edge_contacts = Vec::with_capacity(contacts.len());
    for (m, c) in contacts.iter().enumerate() {
        let n = c.normal.normalize();
        let d = Vector2::new(n.y, -n.x);
        vertices.push(c.point - 0.5 * d);
        vertices.push(c.point + 0.5 * d);
        edge_contacts.push(EdgeContact {
            edge: 2 * m,
            t: 0.5,
            jaw: c.jaw,
        });
    }
    let unit_square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
        .iter()
        .map(|p| Point2::new(p[0], p[1]))
        .collect();
    let object = GraspObject {
        polygon: Polygon::new(unit_square).ok()?,
        vertices_as_written: vertices,
        contacts: edge_contacts,
    };
    let t = vec![0.5; contacts.len()];
    let solve = |preload: Preload, wrench: [f64; 3]| {
        GraspQp::new(&object, planned.friction, preload, wrench, qp)
            .and_then(|mut q| q.grasp_metric(theta, &t))
            .ok()
    };
    let preloaded = solve(Preload::Fixed(planned.preload), planned.wrench)?;
    if planned.torque_robust {
        Some(solve(Preload::Free, [0.0, 0.0, 1.0])? + solve(Preload::Free, [0.0, 0.0, -1.0])?)
    } else {
        Some(preloaded)
    }
}
