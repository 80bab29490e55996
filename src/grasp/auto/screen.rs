//! The candidate screen (module docs of [`super`], step 1).

use std::f64::consts::TAU;

use nalgebra::{Point2, Vector2};

use super::AutoSettings;
use crate::grasp::problem::{EdgeContact, GraspObject, GraspProblem, Jaw};
use crate::grasp::qp::{GraspQp, Preload};

/// One candidate assignment of an object's contacts.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The contacts, jaw 0's first; `t` is the screened edge position (a start's guess).
    pub contacts: Vec<EdgeContact>,
    /// The best grasp metric of the screen (internal units; lower is better).
    pub quality: f64,
    /// The orientation `theta_E - theta_O` where it was found.
    pub theta: f64,
}

/// A jaw placement: the edges holding the jaw's contacts and the contacts' edge positions.
#[derive(Debug, Clone)]
struct Placement {
    contacts: Vec<(usize, f64)>,
}

impl Placement {
    fn edges(&self) -> impl Iterator<Item = usize> + '_ {
        self.contacts.iter().map(|c| c.0)
    }
}

/// `m` contacts evenly spread on edge `e`: `t = i / (m + 1)`.
fn spread(e: usize, m: usize) -> impl Iterator<Item = (usize, f64)> {
    (1..=m).map(move |i| (e, i as f64 / (m + 1) as f64))
}

/// Every placement of `m` contacts on an object with `n` edges: one edge, or two.
fn placements(n: usize, m: usize) -> Vec<Placement> {
    let mut out: Vec<Placement> = (0..n)
        .map(|e| Placement {
            contacts: spread(e, m).collect(),
        })
        .collect();
    if m >= 2 {
        for a in 0..n {
            for b in a + 1..n {
                let first = m.div_ceil(2);
                out.push(Placement {
                    contacts: spread(a, first).chain(spread(b, m - first)).collect(),
                });
            }
        }
    }
    out
}

/// Whether the contact at `t` on edge `e` is reachable by a jaw pushing along `push` (module
/// docs of [`super`]): the inward normal has a positive component along `push`, and the ray
/// from the point against `push` crosses no other edge.
fn reachable(o: &GraspObject, e: usize, t: f64, push: Vector2<f64>) -> bool {
    if o.inward_normal(e).dot(&push) <= 1e-9 {
        return false;
    }
    let p = o.contact_point(e, t);
    let u = -push;
    let n = o.vertices_as_written.len();
    (0..n).filter(|&f| f != e).all(|f| {
        let (a, b) = o.edge_points(f);
        !ray_hits(p, u, a, b)
    })
}

/// Whether the ray `p + s u` (`s > 0`) meets the segment `[a, b]`.
fn ray_hits(p: Point2<f64>, u: Vector2<f64>, a: Point2<f64>, b: Point2<f64>) -> bool {
    let cross = |x: Vector2<f64>, y: Vector2<f64>| x.x * y.y - x.y * y.x;
    let d = b - a;
    let den = cross(u, d);
    if den.abs() < 1e-14 {
        return false;
    }
    let w = a - p;
    let s = cross(w, d) / den;
    let r = cross(w, u) / den;
    s > 1e-9 && (-1e-12..=1.0 + 1e-12).contains(&r)
}

/// The orientations of the grid at which every contact of `placement` on `jaw` is reachable,
/// as a mask (bit `i`: orientation `i`).
fn reach_mask(o: &GraspObject, p: &Placement, jaw: Jaw, thetas: &[f64]) -> Vec<bool> {
    thetas
        .iter()
        .map(|&th| {
            let push = Vector2::new(th.cos(), th.sin()) * jaw.closing_sign();
            p.contacts.iter().all(|&(e, t)| reachable(o, e, t, push))
        })
        .collect()
}

/// The kept candidates of object `k` of `problem` (an auto object: its `auto` counts are
/// used), best first (module docs of [`super`]); empty when none is QP-feasible anywhere.
pub fn candidates(problem: &GraspProblem, k: usize, settings: &AutoSettings) -> Vec<Candidate> {
    let design = &problem.objects[k];
    let Some(auto) = design.auto else {
        return Vec::new();
    };
    let o = &design.object;
    let n = o.vertices_as_written.len();
    let count = settings.orientations.max(1);
    let thetas: Vec<f64> = (0..count)
        .map(|i| -std::f64::consts::PI + TAU * i as f64 / count as f64)
        .collect();
    let jaws = [Jaw::Zero, Jaw::One];
    let per_jaw: [Vec<(Placement, Vec<bool>)>; 2] = [0, 1].map(|j| {
        placements(n, auto.per_jaw[j])
            .into_iter()
            .map(|p| {
                let mask = reach_mask(o, &p, jaws[j], &thetas);
                (p, mask)
            })
            .filter(|(_, m)| m.iter().any(|&b| b))
            .collect()
    });
    let mut found: Vec<Candidate> = Vec::new();
    for (p0, m0) in &per_jaw[0] {
        for (p1, m1) in &per_jaw[1] {
            if p0.edges().any(|e| p1.edges().any(|f| f == e)) {
                continue;
            }
            let both: Vec<usize> = (0..count).filter(|&i| m0[i] && m1[i]).collect();
            if both.is_empty() {
                continue;
            }
            let contacts: Vec<EdgeContact> = p0
                .contacts
                .iter()
                .map(|&(edge, t)| EdgeContact {
                    edge,
                    t: problem.clamp_t(t),
                    jaw: Jaw::Zero,
                })
                .chain(p1.contacts.iter().map(|&(edge, t)| EdgeContact {
                    edge,
                    t: problem.clamp_t(t),
                    jaw: Jaw::One,
                }))
                .collect();
            if let Some((quality, theta)) = screen(problem, o, &contacts, &thetas, &both, settings)
            {
                found.push(Candidate {
                    contacts,
                    quality,
                    theta,
                });
            }
        }
    }
    // Best first; equal scores in the order of the enumeration (stable sort).
    found.sort_by(|a, b| a.quality.total_cmp(&b.quality));
    found.truncate(settings.keep);
    found
}

/// The best grasp metric of `contacts` over the orientations `which` of `thetas`, and where.
fn screen(
    problem: &GraspProblem,
    o: &GraspObject,
    contacts: &[EdgeContact],
    thetas: &[f64],
    which: &[usize],
    settings: &AutoSettings,
) -> Option<(f64, f64)> {
    let object = GraspObject {
        contacts: contacts.to_vec(),
        ..o.clone()
    };
    let t: Vec<f64> = contacts.iter().map(|c| c.t).collect();
    let mk = |p, w| GraspQp::new(&object, problem.friction, p, w, &settings.qp).ok();
    let mut qps: Vec<GraspQp> = if problem.torque_robust {
        vec![
            mk(Preload::Free, [0.0, 0.0, 1.0])?,
            mk(Preload::Free, [0.0, 0.0, -1.0])?,
        ]
    } else {
        vec![mk(Preload::Fixed(problem.preload), problem.wrench)?]
    };
    let mut best: Option<(f64, f64)> = None;
    for &i in which {
        let theta = thetas[i];
        let mut total = 0.0;
        let mut ok = true;
        for q in &mut qps {
            match q.grasp_metric(theta, &t) {
                Ok(m) if m.is_finite() => total += m,
                _ => {
                    ok = false;
                    break;
                }
            }
        }
        if ok && best.is_none_or(|(b, _)| total < b) {
            best = Some((total, theta));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placements_count_single_edges_and_pairs() {
        assert_eq!(placements(4, 1).len(), 4);
        assert_eq!(placements(4, 2).len(), 4 + 6);
        let p = &placements(5, 3)[5];
        assert_eq!(p.contacts, vec![(0, 1.0 / 3.0), (0, 2.0 / 3.0), (1, 0.5)]);
    }

    #[test]
    fn a_ray_meets_a_segment_ahead_only() {
        let p = Point2::new(0.0, 0.0);
        let (a, b) = (Point2::new(1.0, -1.0), Point2::new(1.0, 1.0));
        assert!(ray_hits(p, Vector2::new(1.0, 0.0), a, b));
        assert!(!ray_hits(p, Vector2::new(-1.0, 0.0), a, b));
        assert!(!ray_hits(p, Vector2::new(0.0, 1.0), a, b));
    }
}
