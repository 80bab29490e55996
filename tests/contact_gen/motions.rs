//! The forward constructions: each builds the object's trajectory, its contacts and an
//! effector motion that meets them exactly (Problem (2.3) of thesis Chapter 2), so that the
//! effector motion is a known feasible answer.
//!
//! Effector frame `E`, object frame `O`; `Rel[k]` is the object's pose seen from the effector
//! at step `k`, and the world object pose is `O[k] = E[k] Rel[k]`.

use std::f64::consts::PI;
use std::sync::Arc;

use effopt::contact::{Contact, DofSet};
use effopt::geometry::polygon::cross;
use effopt::geometry::{perp, rotation, Polygon, Pose};
use nalgebra::{Matrix2, Point2, Vector2};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;

use super::shapes::{self, ShapeKind};

/// A constructed motion: what the problem needs plus the known effector poses.
pub struct Motion {
    pub object: Arc<Polygon>,
    pub dofs: DofSet,
    /// `O[k]`, world.
    pub object_poses: Vec<Pose>,
    /// `contacts[k][i]`, object frame.
    pub contacts: Vec<Vec<Contact>>,
    /// The known effector poses `E[k]`, world.
    pub effector: Vec<Pose>,
}

fn sign(rng: &mut ChaCha8Rng) -> f64 {
    if rng.random_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

fn unit(angle: f64) -> Vector2<f64> {
    Vector2::new(angle.cos(), angle.sin())
}

fn angle_of(v: &Vector2<f64>) -> f64 {
    v.y.atan2(v.x)
}

/// A random start pose, coordinates within a few `scale` of the origin.
pub fn random_pose(rng: &mut ChaCha8Rng, scale: f64) -> Pose {
    Pose::new(
        scale * rng.random_range(-2.0..2.0),
        scale * rng.random_range(-2.0..2.0),
        rng.random_range(-PI..PI),
    )
}

/// A smooth effector motion from `start` moving only the coordinates `dofs` allows: each
/// moves by `A (alpha t + (1 - alpha) sin(omega pi t))`, `t = k / n_t`.
pub fn effector_motion(
    rng: &mut ChaCha8Rng,
    dofs: DofSet,
    start: Pose,
    n_t: usize,
    scale: f64,
) -> Vec<Pose> {
    let mut curves = [(0.0, 0.0, 0.0); 3];
    for (c, curve) in curves.iter_mut().enumerate() {
        if dofs.allows(c) {
            let amplitude = if c == 2 {
                rng.random_range(0.3..1.2)
            } else {
                scale * rng.random_range(0.2..1.0)
            };
            *curve = (
                amplitude * sign(rng),
                rng.random_range(0.0..1.0),
                rng.random_range(0.5..1.5),
            );
        }
    }
    (0..=n_t)
        .map(|k| {
            let t = k as f64 / n_t as f64;
            let d: Vec<f64> = curves
                .iter()
                .map(|&(a, alpha, omega)| a * (alpha * t + (1.0 - alpha) * (omega * PI * t).sin()))
                .collect();
            Pose::new(start.x + d[0], start.y + d[1], start.theta + d[2])
        })
        .collect()
}

fn world_poses(effector: &[Pose], rel: &[Pose]) -> Vec<Pose> {
    effector
        .iter()
        .zip(rel)
        .map(|(e, r)| e.compose(r))
        .collect()
}

/// A contact's path along an object edge: from `a + u0 d` to `a + u1 d` (unit `d`), the
/// tangent `sign * d`.
struct EdgePath {
    a: Point2<f64>,
    d: Vector2<f64>,
    u0: f64,
    u1: f64,
    sign: f64,
}

/// The effector rigidly following the object: `Rel` constant, so every contact fixed in `E`
/// stays put; a contact may also slide along its object edge (the effector surface traced is
/// then that edge, seen from `E`). `n_c` contacts, each on an edge (tangent along it) or at a
/// vertex (tangent along an incident edge).
pub fn follow(
    rng: &mut ChaCha8Rng,
    kind: ShapeKind,
    dofs: DofSet,
    n_c: usize,
    n_t: usize,
    scale: f64,
) -> Motion {
    let object = Arc::new(shapes::object(rng, kind, scale));
    let n_edges = object.len();
    let first = rng.random_range(0..n_edges);
    // Distinct edges (n_c <= 3 <= n_edges), spread round the polygon.
    let edges: Vec<usize> = (0..n_c)
        .map(|i| (first + i * n_edges / n_c) % n_edges)
        .collect();
    let rel = Pose::new(
        scale * rng.random_range(-1.0..1.0),
        scale * rng.random_range(-1.0..1.0),
        rng.random_range(-PI..PI),
    );
    let paths: Vec<EdgePath> = edges
        .iter()
        .map(|&e| {
            let (a, b) = object.edge(e);
            let len = (b - a).norm();
            let d = (b - a) / len;
            // A vertex contact only at a convex vertex: at a reflex one the tangent's opposite
            // sense points into the object (the file contract refuses it).
            let (prev, _) = object.edge(e + n_edges - 1);
            let convex = cross(&(a - prev), &d) > 0.0;
            let roll: f64 = rng.random_range(0.0..1.0);
            let (u0, u1) = if roll < 0.25 && convex {
                (0.0, 0.0) // at the edge's start vertex
            } else if roll < 0.6 {
                let u0 = len * rng.random_range(0.1..0.9);
                (u0, len * rng.random_range(0.1..0.9)) // sliding along the edge
            } else {
                let u = len * rng.random_range(0.1..0.9);
                (u, u)
            };
            EdgePath {
                a,
                d,
                u0,
                u1,
                sign: sign(rng),
            }
        })
        .collect();
    let start = random_pose(rng, scale);
    let effector = effector_motion(rng, dofs, start, n_t, scale);
    let contacts = (0..=n_t)
        .map(|k| {
            let t = k as f64 / n_t as f64;
            paths
                .iter()
                .map(|p| Contact {
                    point_o: p.a + p.d * (p.u0 + (p.u1 - p.u0) * t),
                    tangent_o: p.d * p.sign,
                })
                .collect()
        })
        .collect();
    Motion {
        object,
        dofs,
        object_poses: world_poses(&effector, &vec![rel; n_t + 1]),
        contacts,
        effector,
    }
}

/// A discrete convex effector profile in `E` satisfying the trapezoidal continuity (2.1)
/// exactly: tangent angles `psi_k` increasing (turning left, total `turn < pi`), chord `k`
/// along the mean of its end tangents with length `lengths[k - 1]`, so `p_k - p_{k-1} =
/// s_k (t_{k-1} + t_k) / 2`. The effector's material is on the left of each tangent; every
/// profile point lies strictly left of every other point's tangent line.
pub struct Profile {
    pub points: Vec<Point2<f64>>,
    pub tangents: Vec<Vector2<f64>>,
    /// Chord lengths, `k = 1..=n_t`.
    pub lengths: Vec<f64>,
}

/// `n` positive weights with a mean of 1, each within a factor 3 of the others.
fn jitter(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let w: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..1.5)).collect();
    let mean = w.iter().sum::<f64>() / n as f64;
    w.iter().map(|x| x / mean).collect()
}

/// The [`Profile`] from `origin` with first tangent angle `psi0`, `n_t` chords of total length
/// `length` turning by `turn` in all (each step's share jittered).
pub fn convex_profile(
    rng: &mut ChaCha8Rng,
    n_t: usize,
    turn: f64,
    length: f64,
    origin: Point2<f64>,
    psi0: f64,
) -> Profile {
    let turns = jitter(rng, n_t);
    let lengths: Vec<f64> = jitter(rng, n_t)
        .iter()
        .map(|w| w * length / n_t as f64)
        .collect();
    let mut psi = psi0;
    let mut points = vec![origin];
    let mut tangents = vec![unit(psi0)];
    for k in 1..=n_t {
        psi += turns[k - 1] * turn / n_t as f64;
        let t = unit(psi);
        let mean = 0.5 * (tangents[k - 1] + t);
        let p = points[k - 1] + mean * (lengths[k - 1] / mean.norm());
        points.push(p);
        tangents.push(t);
    }
    Profile {
        points,
        tangents,
        lengths,
    }
}

/// Where the object touches the profile: the contact point `c_k` (object frame) and the
/// object's supporting direction `d_o` there (the object on its left).
pub enum Touch {
    /// A hull edge from `a` along `d_o`, the contact at `a + u_k d_o`.
    Edge {
        a: Point2<f64>,
        d_o: Vector2<f64>,
        u: Vec<f64>,
    },
    /// A hull vertex with a supporting direction.
    Vertex(shapes::Support),
}

/// How the object moves on the profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rolling {
    /// A hull edge rolls without slipping (the contact moves back along the edge by each
    /// chord's length).
    Roll,
    /// A hull edge slides and rolls: the contact moves along the edge independently of the
    /// profile.
    Slide,
    /// A hull vertex rocks and slides along the profile.
    Rock,
}

/// The object rolled, slid or rocked on a convex effector profile: at step `k` the object's
/// supporting line at its contact point is the profile's tangent line at `p_k`, the object on
/// the side away from the effector, so the contact point and tangent match exactly and no
/// profile point enters any snapshot of the object. The effector moves in `dofs`; one contact.
pub fn on_profile(
    rng: &mut ChaCha8Rng,
    kind: ShapeKind,
    rolling: Rolling,
    dofs: DofSet,
    n_t: usize,
    scale: f64,
) -> Motion {
    let object = Arc::new(shapes::object(rng, kind, scale));
    let turn = rng.random_range(0.3..2.0);
    let (touch, length, edge_length) = loop {
        match rolling {
            Rolling::Rock => {
                if let Some(s) = shapes::hull_vertex(rng, &object) {
                    break (Touch::Vertex(s), scale * rng.random_range(0.2..0.8), 0.0);
                }
            }
            Rolling::Roll | Rolling::Slide => {
                let hull = shapes::hull_edges(&object);
                let (a, b) = hull[rng.random_range(0..hull.len())];
                let len = (b - a).norm();
                let d_o = (b - a) / len;
                if rolling == Rolling::Roll {
                    // `u` is filled in once the chord lengths are known.
                    break (
                        Touch::Edge { a, d_o, u: vec![] },
                        len * rng.random_range(0.3..0.6),
                        len,
                    );
                }
                let (u0, u1) = (
                    len * rng.random_range(0.1..0.9),
                    len * rng.random_range(0.1..0.9),
                );
                let u = (0..=n_t)
                    .map(|k| u0 + (u1 - u0) * k as f64 / n_t as f64)
                    .collect();
                break (
                    Touch::Edge { a, d_o, u },
                    scale * rng.random_range(0.3..1.0),
                    len,
                );
            }
        }
    };
    let origin = Point2::new(
        scale * rng.random_range(-1.0..1.0),
        scale * rng.random_range(-1.0..1.0),
    );
    let psi0 = rng.random_range(-PI..PI);
    let profile = convex_profile(rng, n_t, turn, length, origin, psi0);
    let touch = match touch {
        Touch::Edge { a, d_o, u } if u.is_empty() => {
            // Start near the edge's end and roll back towards its start (the profile is at
            // most 0.6 of the edge long).
            let mut u = vec![0.9 * edge_length];
            for l in &profile.lengths {
                u.push(u.last().unwrap() - l);
            }
            Touch::Edge { a, d_o, u }
        }
        t => t,
    };
    let (c, d_o): (Vec<Point2<f64>>, Vector2<f64>) = match &touch {
        Touch::Edge { a, d_o, u } => (u.iter().map(|&u| a + d_o * u).collect(), *d_o),
        Touch::Vertex(s) => (vec![s.point; n_t + 1], s.direction),
    };
    // Rel[k] maps d_o to -t_k and c_k to p_k.
    let rel: Vec<Pose> = (0..=n_t)
        .map(|k| {
            let beta = angle_of(&-profile.tangents[k]) - angle_of(&d_o);
            let tau = profile.points[k].coords - rotation(beta) * c[k].coords;
            Pose::new(tau.x, tau.y, beta)
        })
        .collect();
    let s = sign(rng);
    let contacts = c
        .iter()
        .map(|&point_o| {
            vec![Contact {
                point_o,
                tangent_o: d_o * s,
            }]
        })
        .collect();
    let start = random_pose(rng, scale);
    let effector = effector_motion(rng, dofs, start, n_t, scale);
    Motion {
        object,
        dofs,
        object_poses: world_poses(&effector, &rel),
        contacts,
        effector,
    }
}

/// The object tumbling between two circular fingers of the effector, one hull edge tangent to
/// each circle (the object outside both): with the object's turn `beta` chosen, the two
/// tangencies fix its translation (a 2 x 2 linear system), and the chord between two points of
/// a circle is parallel to the mean of their tangents, so continuity (2.1) holds exactly for
/// both contacts. Two contacts; the effector moves in `dofs`.
pub fn rollers(
    rng: &mut ChaCha8Rng,
    kind: ShapeKind,
    dofs: DofSet,
    n_t: usize,
    scale: f64,
) -> Motion {
    loop {
        if let Some(m) = try_rollers(rng, kind, dofs, n_t, scale) {
            return m;
        }
    }
}

fn try_rollers(
    rng: &mut ChaCha8Rng,
    kind: ShapeKind,
    dofs: DofSet,
    n_t: usize,
    scale: f64,
) -> Option<Motion> {
    let object = Arc::new(shapes::object(rng, kind, scale));
    let hull = shapes::hull_edges(&object);
    let ia = rng.random_range(0..hull.len());
    let ib = rng.random_range(0..hull.len());
    let edge = |i: usize| {
        let (a, b) = hull[i];
        let len = (b - a).norm();
        let d = (b - a) / len;
        (a, d, -perp(&d), len)
    };
    let (a_a, d_a, n_a, len_a) = edge(ia);
    let (a_b, d_b, n_b, len_b) = edge(ib);
    // Edges far from parallel: the two tangencies then fix the translation well.
    if ia == ib || (n_a.x * n_b.y - n_a.y * n_b.x).abs() < 0.3 {
        return None;
    }
    let radius_a = scale * rng.random_range(0.2..0.8);
    let radius_b = scale * rng.random_range(0.2..0.8);
    let centre_a = a_a + d_a * (len_a * rng.random_range(0.4..0.6)) + n_a * radius_a;
    let centre_b = a_b + d_b * (len_b * rng.random_range(0.4..0.6)) + n_b * radius_b;
    let total = rng.random_range(0.15..0.5) * sign(rng);
    let alpha = rng.random_range(0.0..1.0);
    // A global placement of the pair of fingers in E.
    let place = Pose::new(
        scale * rng.random_range(-1.0..1.0),
        scale * rng.random_range(-1.0..1.0),
        rng.random_range(-PI..PI),
    );
    let mut rel = Vec::with_capacity(n_t + 1);
    let mut contacts = Vec::with_capacity(n_t + 1);
    let (sa, sb) = (sign(rng), sign(rng));
    for k in 0..=n_t {
        let t = k as f64 / n_t as f64;
        let beta = total * (alpha * t + (1.0 - alpha) * t * t);
        let r = rotation(beta);
        let (na, nb) = (r * n_a, r * n_b);
        // n_X . (c_X - (R a_X + tau)) = radius_X: the circle outside the edge line, tangent.
        let m = Matrix2::new(na.x, na.y, nb.x, nb.y);
        let rhs = Vector2::new(
            na.dot(&(centre_a.coords - r * a_a.coords)) - radius_a,
            nb.dot(&(centre_b.coords - r * a_b.coords)) - radius_b,
        );
        let tau = m.try_inverse()? * rhs;
        let q_a = centre_a - na * radius_a;
        let q_b = centre_b - nb * radius_b;
        let to_object = |q: Point2<f64>| Point2::from(r.transpose() * (q.coords - tau));
        let (p_a, p_b) = (to_object(q_a), to_object(q_b));
        // Each contact stays inside its edge.
        let ua = (p_a - a_a).dot(&d_a);
        let ub = (p_b - a_b).dot(&d_b);
        if !(0.05 * len_a..=0.95 * len_a).contains(&ua)
            || !(0.05 * len_b..=0.95 * len_b).contains(&ub)
        {
            return None;
        }
        rel.push(place.compose(&Pose::new(tau.x, tau.y, beta)));
        contacts.push(vec![
            Contact {
                point_o: p_a,
                tangent_o: d_a * sa,
            },
            Contact {
                point_o: p_b,
                tangent_o: d_b * sb,
            },
        ]);
    }
    let start = random_pose(rng, scale);
    let effector = effector_motion(rng, dofs, start, n_t, scale);
    Some(Motion {
        object,
        dofs,
        object_poses: world_poses(&effector, &rel),
        contacts,
        effector,
    })
}
