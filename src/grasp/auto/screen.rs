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

/// How many assignments of an auto object's contacts there are before the grasp QP screens
/// them (what `effopt check` reports, without solving a QP).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AssignmentCount {
    /// Assignments enumerated: a placement per jaw on disjoint edges.
    pub enumerated: usize,
    /// Of those, the ones whose contacts are all reachable at some orientation of the grid
    /// (the ones the QP screen solves).
    pub reachable: usize,
}

/// The screen's grid of orientations.
fn grid(settings: &AutoSettings) -> Vec<f64> {
    let count = settings.orientations.max(1);
    (0..count)
        .map(|i| -std::f64::consts::PI + TAU * i as f64 / count as f64)
        .collect()
}

/// An assignment's contacts and the grid orientations at which all of them are reachable.
type Reachable = (Vec<EdgeContact>, Vec<usize>);

/// The assignments of auto object `k`: per jaw-placement pair on disjoint edges, the grid
/// orientations at which every contact is reachable (empty: never), and the enumerated count.
fn assignments(problem: &GraspProblem, k: usize, thetas: &[f64]) -> (Vec<Reachable>, usize) {
    let design = &problem.objects[k];
    let Some(auto) = design.auto else {
        return (Vec::new(), 0);
    };
    let o = &design.object;
    let n = o.vertices_as_written.len();
    let jaws = [Jaw::Zero, Jaw::One];
    let per_jaw: [Vec<(Placement, Vec<bool>)>; 2] = [0, 1].map(|j| {
        placements(n, auto.per_jaw[j])
            .into_iter()
            .map(|p| {
                let mask = reach_mask(o, &p, jaws[j], thetas);
                (p, mask)
            })
            .collect()
    });
    let mut enumerated = 0;
    let mut out = Vec::new();
    for (p0, m0) in &per_jaw[0] {
        for (p1, m1) in &per_jaw[1] {
            if p0.edges().any(|e| p1.edges().any(|f| f == e)) {
                continue;
            }
            enumerated += 1;
            let both: Vec<usize> = (0..thetas.len()).filter(|&i| m0[i] && m1[i]).collect();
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
            out.push((contacts, both));
        }
    }
    (out, enumerated)
}

/// The assignments of object `k` of `problem` before the QP screen (geometry only: cheap);
/// zero for a hand-placed object.
pub fn count_assignments(
    problem: &GraspProblem,
    k: usize,
    settings: &AutoSettings,
) -> AssignmentCount {
    let (reachable, enumerated) = assignments(problem, k, &grid(settings));
    AssignmentCount {
        enumerated,
        reachable: reachable.len(),
    }
}

/// The kept candidates of object `k` of `problem` (an auto object: its `auto` counts are
/// used), best first (module docs of [`super`]); empty when none is QP-feasible anywhere.
pub fn candidates(problem: &GraspProblem, k: usize, settings: &AutoSettings) -> Vec<Candidate> {
    let o = &problem.objects[k].object;
    let thetas = grid(settings);
    let mut found: Vec<Candidate> = Vec::new();
    for (contacts, both) in assignments(problem, k, &thetas).0 {
        if let Some((quality, theta)) = screen(problem, o, &contacts, &thetas, &both, settings) {
            found.push(Candidate {
                contacts,
                quality,
                theta,
            });
        }
    }
    // Best first; equal scores in the order of the enumeration (stable sort).
    found.sort_by(|a, b| a.quality.total_cmp(&b.quality));
    found.truncate(settings.keep);
    found
}

/// Whether every contact of `contacts` is reachable by its jaw at orientation `theta`.
fn all_reachable(o: &GraspObject, contacts: &[EdgeContact], theta: f64) -> bool {
    let axis = Vector2::new(theta.cos(), theta.sin());
    contacts
        .iter()
        .all(|c| reachable(o, c.edge, c.t, axis * c.jaw.closing_sign()))
}

/// The best grasp metric of `contacts` over the orientations `which` of `thetas`, refined
/// around the best one ([`AutoSettings::refinements`] halvings of the grid step, each trying
/// one step either side where every contact stays reachable), and where.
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
    // The summed metric at `theta` (the NLP's cost sums the torque-robust pair), `None` where
    // a QP is infeasible.
    let mut metric = |theta: f64| -> Option<f64> {
        let mut total = 0.0;
        for q in &mut qps {
            match q.grasp_metric(theta, &t) {
                Ok(m) if m.is_finite() => total += m,
                _ => return None,
            }
        }
        Some(total)
    };
    let mut best: Option<(f64, f64)> = None;
    for &i in which {
        let theta = thetas[i];
        if let Some(total) = metric(theta) {
            if best.is_none_or(|(b, _)| total < b) {
                best = Some((total, theta));
            }
        }
    }
    let (mut value, mut theta) = best?;
    let mut step = TAU / thetas.len().max(1) as f64;
    for _ in 0..settings.refinements {
        step *= 0.5;
        let centre = theta;
        for trial in [centre - step, centre + step] {
            if !all_reachable(&object, contacts, trial) {
                continue;
            }
            if let Some(total) = metric(trial) {
                if total < value {
                    (value, theta) = (total, trial);
                }
            }
        }
    }
    Some((value, theta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placements_count_single_edges_and_pairs() {
        assert_eq!(placements(4, 1).len(), 4);
        assert_eq!(placements(4, 2).len(), 4 + 6);
    }

    #[test]
    fn a_square_has_its_assignments_counted_without_a_qp() {
        let text = "kind = \"grasp\"\nfriction = 0.3\n[[objects]]\n\
                    polygon = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]\n\
                    pose = [0.0, 0.0, 0.0]\ncontacts = { auto = [1, 1] }\n";
        let p = match crate::io::parse_str(text, crate::io::Format::Toml, "t.toml".as_ref()) {
            Ok(crate::io::Problem::Grasp(p)) => p,
            other => panic!("{other:?}"),
        };
        let count = count_assignments(&p, 0, &AutoSettings::default());
        // One edge per jaw, distinct: 4 x 3; every one reachable somewhere (adjacent faces
        // too, at the orientations between them).
        assert_eq!(count.enumerated, 12);
        assert_eq!(count.reachable, 12);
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
