//! Non-penetration written per (contact point, member) pair (Eq. (2.2) through the union's
//! members): the union `U_{j != k} Psi^E[j]` contains no point exactly when no member does,
//! so `phi[k](p_i^E[k]) >= 0` holds exactly when `phi_m(p_i^E[k]) >= 0` for every member `m`.
//!
//! A member `m` is a polygon fixed in a world frame `F_m` at step `j_m`: an object snapshot
//! (`Psi^O[j]` at `O[j]`) or an obstacle (at the identity) seen at step `j`. Seen from the
//! effector it is posed `E[j]^{-1} F_m`. The pair row of contact `i` at step `k` with member `m`
//! is, written in the world frame of step `j`,
//!
//! `phi_m(y)`, `y = E[j] E[k]^{-1} w_i[k] = R(theta_j - theta_k) (w_i[k] - t_k) + t_j`,
//!
//! the exact signed distance of the member polygon at `F_m^{-1} y`: it depends on `E[k]` and
//! `E[j]` only (a sparse Jacobian row), and is C1 outside a convex member.
//!
//! Which pairs become rows is decided by constraint generation (see `crate::contact`): every
//! pair is bounded below by the member's enclosing circle; of the pairs whose exact value is
//! within a margin, each point keeps a few ([`select`]), so that the rows grow linearly in
//! `N_t` even where all snapshots coincide; after a solve every pair is checked again.

use std::sync::Arc;

use nalgebra::{Matrix2, Point2, Vector2};

use crate::contact::kinematics::Kinematics;
use crate::contact::member_sdf::{bounding_circle, member_edge_lines, member_sdf};
use crate::contact::problem::ContactProblem;
use crate::geometry::{perp, rotation, Polygon, Pose};

/// One member of the non-penetration or obstacle composites.
#[derive(Debug, Clone)]
pub(crate) struct PairMember {
    pub polygon: Arc<Polygon>,
    /// `F_m`, the member's world frame.
    pub frame: Pose,
    /// The step `j` whose effector pose sees it.
    pub step: usize,
    /// True for an object snapshot (counts in `J_d`), false for an obstacle.
    pub object: bool,
    /// The enclosing circle, polygon frame.
    pub circle: (Point2<f64>, f64),
    /// The row's value is the largest edge-line distance
    /// ([`crate::contact::member_sdf::member_edge_lines`], a convex member only) instead of
    /// the exact signed distance: the first phase of a solve with `J_d` (see
    /// `crate::contact::driver`).
    pub edge_lines: bool,
}

/// Every member of a problem: object snapshots `0..=N_t` (member `j` is step `j`), then the
/// obstacles at every step (`N_t + 1 + j N_obs + o`).
pub(crate) fn members(problem: &ContactProblem) -> Vec<PairMember> {
    let mut out = Vec::new();
    for (j, s) in problem.steps.iter().enumerate() {
        out.push(PairMember {
            circle: bounding_circle(&s.object),
            polygon: s.object.clone(),
            frame: s.pose,
            step: j,
            object: true,
            edge_lines: false,
        });
    }
    let obstacles: Vec<Arc<Polygon>> = problem
        .obstacles
        .iter()
        .map(|p| Arc::new(p.clone()))
        .collect();
    for j in 0..problem.steps.len() {
        for p in &obstacles {
            out.push(PairMember {
                circle: bounding_circle(p),
                polygon: p.clone(),
                frame: Pose::identity(),
                step: j,
                object: false,
                edge_lines: false,
            });
        }
    }
    out
}

/// A pair row: contact `i` at step `k` against member `m`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(crate) struct Pair {
    pub k: u32,
    pub i: u32,
    pub m: u32,
}

/// The value and first and second derivatives of one pair row with respect to
/// `(E[j], E[k])` (six coordinates `x_j, y_j, theta_j, x_k, y_k, theta_k`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct PairEval {
    pub value: f64,
    pub d_j: [f64; 3],
    pub d_k: [f64; 3],
    /// Lower triangle not needed by callers: the full symmetric 6 x 6.
    pub hessian: [[f64; 6]; 6],
}

/// `y = E[j] E[k]^{-1} w` and the member's query point `F_m^{-1} y`.
#[inline]
fn pair_point(w: &Point2<f64>, ek: &Pose, ej: &Pose) -> (Point2<f64>, Vector2<f64>) {
    let u = rotation(ej.theta - ek.theta) * (w - Point2::new(ek.x, ek.y));
    (Point2::new(ej.x, ej.y) + u, u)
}

/// The member's signed distance at `y` (world), a cheap lower bound first: `None` when the
/// bound exceeds `cutoff`.
#[inline]
pub(crate) fn pair_value_within(member: &PairMember, y: &Point2<f64>, cutoff: f64) -> Option<f64> {
    let q = member.frame.inverse_transform_point(y);
    let (c, r) = member.circle;
    if (q - c).norm() - r > cutoff {
        return None;
    }
    let v = member_sdf(&member.polygon, &q).value;
    (v <= cutoff).then_some(v)
}

/// The pair row's value, and its derivatives when `second` (the Hessian) or always the
/// gradient.
pub(crate) fn pair_eval(
    kin: &Kinematics,
    member: &PairMember,
    pair: Pair,
    poses: &[Pose],
    second: bool,
) -> PairEval {
    let (k, i) = (pair.k as usize, pair.i as usize);
    let ek = &poses[k];
    let ej = &poses[member.step];
    let w = kin.w[k * kin.n_c + i];
    let (y, u) = pair_point(&w, ek, ej);
    let q = member.frame.inverse_transform_point(&y);
    let s = if member.edge_lines {
        member_edge_lines(&member.polygon, &q)
    } else {
        member_sdf(&member.polygon, &q)
    };
    let rf = rotation(member.frame.theta);
    let g = rf * s.gradient; // d phi / d y
    let ra = rotation(ej.theta - ek.theta);
    let pu = perp(&u);
    // dy / d(E_j, E_k), 2 x 6: [I | perp(u) | -R(alpha) | -perp(u)].
    let mut jy = nalgebra::SMatrix::<f64, 2, 6>::zeros();
    jy[(0, 0)] = 1.0;
    jy[(1, 1)] = 1.0;
    jy[(0, 2)] = pu.x;
    jy[(1, 2)] = pu.y;
    let mra: Matrix2<f64> = -ra;
    jy.fixed_view_mut::<2, 2>(0, 3).copy_from(&mra);
    jy[(0, 5)] = -pu.x;
    jy[(1, 5)] = -pu.y;
    let grad = jy.transpose() * g;
    let mut hessian = [[0.0; 6]; 6];
    if second {
        let hy = rf * s.hessian * rf.transpose();
        let h = jy.transpose() * hy * jy;
        for a in 0..6 {
            for b in 0..6 {
                hessian[a][b] = h[(a, b)];
            }
        }
        // sum_c g_c d^2 y_c: theta-theta terms (-u, -u, +u) and theta-t_k terms.
        let gu = g.dot(&u);
        hessian[2][2] -= gu;
        hessian[5][5] -= gu;
        hessian[2][5] += gu;
        hessian[5][2] += gu;
        for c in 0..2 {
            let col = perp(&ra.column(c).into_owned());
            let v = g.dot(&col);
            hessian[2][3 + c] -= v;
            hessian[3 + c][2] -= v;
            hessian[5][3 + c] += v;
            hessian[3 + c][5] += v;
        }
    }
    PairEval {
        value: s.value,
        d_j: [grad[0], grad[1], grad[2]],
        d_k: [grad[3], grad[4], grad[5]],
        hessian,
    }
}

/// Whether two consecutive object snapshots coincide as seen from the effector at `poses`:
/// the same polygon posed `E[j]^{-1} O[j]` within `1e-9` (lengths relative to the polygon's
/// enclosing radius, and radians). This is the degenerate start of a stationary effector on a
/// stationary object, or of the effector following the object (the default guess of a 3-DOF
/// problem): every contact point lies on the boundary of its neighbours, so every pair row
/// between them is active at once, and no first-order motion other than a rigid one keeps
/// them all (docs/contact-solver.md).
pub(crate) fn coinciding_snapshots(members: &[PairMember], poses: &[Pose]) -> bool {
    let objects: Vec<&PairMember> = members.iter().filter(|m| m.object).collect();
    objects
        .windows(2)
        .any(|w| seen_alike(w[0], w[1], poses, 1e-9))
}

/// Whether every two consecutive object snapshots coincide as seen from the effector at
/// `poses` (as in [`coinciding_snapshots`], within [`ALL_COINCIDE_TOLERANCE`]): the start of the effector rigidly following the
/// object, where every contact point lies on the boundary of every other snapshot and all
/// its pairs have the same value, 0.
pub(crate) fn all_snapshots_coincide(members: &[PairMember], poses: &[Pose]) -> bool {
    let objects: Vec<&PairMember> = members.iter().filter(|m| m.object).collect();
    objects.len() > 1
        && objects
            .windows(2)
            .all(|w| seen_alike(w[0], w[1], poses, ALL_COINCIDE_TOLERANCE))
}

/// The relative tolerance of [`all_snapshots_coincide`]: it only chooses how many first rows
/// a point gets, so it is looser than [`coinciding_snapshots`]'s `1e-9`, which the projected
/// start of follow-xyt seed 15 of the generated family (three contacts, dofs x, y, theta)
/// misses at some steps.
const ALL_COINCIDE_TOLERANCE: f64 = 1e-6;

/// The same polygon posed `E[j]^{-1} O[j]` within `tol` (lengths relative to the polygon's
/// enclosing radius, and radians).
fn seen_alike(a: &PairMember, b: &PairMember, poses: &[Pose], tol: f64) -> bool {
    let seen = |m: &PairMember| poses[m.step].inverse().compose(&m.frame);
    let same_polygon =
        Arc::ptr_eq(&a.polygon, &b.polygon) || a.polygon.vertices() == b.polygon.vertices();
    let (pa, pb) = (seen(a), seen(b));
    let scale = a.circle.1.max(f64::MIN_POSITIVE);
    same_polygon
        && (pa.x - pb.x).hypot(pa.y - pb.y) <= tol * scale
        && (pa.theta - pb.theta).abs() <= tol
}

/// The world position `y` the effector-attached point of contact `i` at step `k` has at step
/// `j`, for the candidate scan.
#[inline]
pub(crate) fn seen_at(
    kin: &Kinematics,
    poses: &[Pose],
    k: usize,
    i: usize,
    j: usize,
) -> Point2<f64> {
    pair_point(&kin.w[k * kin.n_c + i], &poses[k], &poses[j]).0
}

/// The most pairs a point keeps by value and, as many again, by time when they are chosen
/// ([`select`]): the rows grow linearly in `N_t` where many snapshots coincide or are near,
/// and up to `N_t = 24` every pair within the margin is kept, as before the cap (the
/// examples' `N_t = 20` rows are unchanged; with 4 the square slide took 322 iterations
/// instead of 162, docs/contact-solver.md).
pub(crate) const PAIRS_PER_POINT: usize = 12;

/// The cap of [`PAIRS_PER_POINT`] for the first rows at a start where every snapshot
/// coincides ([`all_snapshots_coincide`]) and continuity leaves no free variable per step
/// (`N_c >= N_d`): there each point's pairs all have the value 0 and are told apart by time
/// only, and with 12 (the 24 nearest snapshots) the rows outnumber the variables 6-10 times,
/// all active at once. On the generated family (2026-12-17) each iteration then cost 0.3-0.7
/// CPU s, nearly all in the linear solver's dense fronts (`dgemm` 89% of a `perf` profile),
/// and such proximity cases ran out of their 5 CPU s; with 3 (the 6 nearest in time;
/// constraint generation adds the others where they are violated) they end `solved`. Not
/// where continuity leaves freedom (`N_c < N_d`): the square slide (every snapshot coincides
/// at its start) then took 171 iterations instead of 50.
pub(crate) const COINCIDING_PAIRS_PER_POINT: usize = 3;

/// The selection was stopped (see [`select`]'s `stop`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Stopped;

/// The pairs that become rows, chosen per contact point (`k`, `i`) among the pairs whose
/// slack `phi_m(p_i^E[k]) - bound(k, i, m)` is at most `margin` (`bound` is `0`, or the
/// point's epigraph variable for an object member):
///
/// - the [`PAIRS_PER_POINT`] of lowest slack (the violated ones first),
/// - the [`PAIRS_PER_POINT`] nearest in time (`|j_m - k|`, then the slack): where snapshots
///   coincide (the effector following the object) every member has the same value, and the
///   neighbours in time are the ones the motion separates last,
/// - when `nearest`, the point's nearest object snapshot, within the margin or not (the
///   epigraph of `J_d` needs a row per point).
///
/// Pairs for which `skip` holds (rows already written) are not chosen; the lowest slack of the
/// pairs not skipped is returned with the chosen ones. The choice is not a bound:
/// a pair left out can end violated, and constraint generation (`crate::contact::driver`)
/// checks every pair exactly after each solve and adds the violated ones. The scan costs one
/// bounding-circle test per (point, member) pair and stores at most `2 PAIRS_PER_POINT + 1`
/// pairs per point. `stop` is polled once per point; when it returns true the scan ends with
/// [`Stopped`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn select(
    kin: &Kinematics,
    members: &[PairMember],
    poses: &[Pose],
    margin: f64,
    bound: impl Fn(usize, usize, &PairMember) -> f64,
    nearest: bool,
    skip: impl Fn(Pair) -> bool,
    stop: &mut dyn FnMut() -> bool,
) -> Result<(Vec<Pair>, f64), Stopped> {
    select_capped(
        kin,
        members,
        poses,
        margin,
        bound,
        nearest,
        skip,
        stop,
        PAIRS_PER_POINT,
    )
}

/// [`select`] with `cap` in place of [`PAIRS_PER_POINT`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn select_capped(
    kin: &Kinematics,
    members: &[PairMember],
    poses: &[Pose],
    margin: f64,
    bound: impl Fn(usize, usize, &PairMember) -> f64,
    nearest: bool,
    skip: impl Fn(Pair) -> bool,
    stop: &mut dyn FnMut() -> bool,
    cap: usize,
) -> Result<(Vec<Pair>, f64), Stopped> {
    let mut out = Vec::new();
    let mut lowest = f64::INFINITY;
    let (pv, pt) = (cap, cap);
    // (slack, |j - k|, m) of the point's candidates.
    let mut cands: Vec<(f64, usize, u32)> = Vec::new();
    for k in 0..=kin.n_t {
        for i in 0..kin.n_c {
            if stop() {
                return Err(Stopped);
            }
            cands.clear();
            let mut best: Option<(f64, u32)> = None;
            for (m, member) in members.iter().enumerate() {
                if member.step == k {
                    continue;
                }
                let b = bound(k, i, member);
                let mut cutoff = b + margin;
                if nearest && member.object {
                    cutoff = cutoff.max(best.map_or(f64::INFINITY, |x| x.0));
                }
                let y = seen_at(kin, poses, k, i, member.step);
                let Some(v) = pair_value_within(member, &y, cutoff) else {
                    continue;
                };
                let pair = Pair {
                    k: k as u32,
                    i: i as u32,
                    m: m as u32,
                };
                if nearest && member.object && best.is_none_or(|x| v < x.0) {
                    best = Some((v, m as u32));
                }
                if v - b <= margin && !skip(pair) {
                    lowest = lowest.min(v - b);
                    cands.push((v - b, member.step.abs_diff(k), m as u32));
                }
            }
            let push = |out: &mut Vec<Pair>, m: u32| {
                out.push(Pair {
                    k: k as u32,
                    i: i as u32,
                    m,
                })
            };
            if let Some((_, m)) = best {
                if !skip(Pair {
                    k: k as u32,
                    i: i as u32,
                    m,
                }) {
                    push(&mut out, m);
                }
            }
            if cands.len() <= pv + pt {
                for c in &cands {
                    push(&mut out, c.2);
                }
                continue;
            }
            let by_slack = |a: &(f64, usize, u32), b: &(f64, usize, u32)| {
                a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2))
            };
            if pv > 0 {
                cands.select_nth_unstable_by(pv - 1, by_slack);
            }
            for c in &cands[..pv] {
                push(&mut out, c.2);
            }
            let rest = &mut cands[pv..];
            let by_time = |a: &(f64, usize, u32), b: &(f64, usize, u32)| {
                a.1.cmp(&b.1).then(a.0.total_cmp(&b.0)).then(a.2.cmp(&b.2))
            };
            if pt > 0 {
                rest.select_nth_unstable_by(pt - 1, by_time);
            }
            for c in &rest[..pt] {
                push(&mut out, c.2);
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    Ok((out, lowest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::samples;

    /// At the square slide's coinciding start every pair is at value 0: each point keeps at
    /// most `2 PAIRS_PER_POINT + 1` of them, among them its neighbours in time, and a pair
    /// already among the rows is not chosen again.
    #[test]
    fn select_caps_each_point_and_keeps_the_neighbours_in_time() {
        let n_t = 60;
        let problem = samples::square_slide(n_t);
        let kin = Kinematics::new(&problem);
        let members = members(&problem);
        let poses = vec![Pose::identity(); n_t + 1];
        let margin = 0.1;
        let (all, lowest) = select(
            &kin,
            &members,
            &poses,
            margin,
            |_, _, _| 0.0,
            true,
            |_| false,
            &mut || false,
        )
        .unwrap();
        assert!(lowest.abs() < 1e-12, "{lowest}");
        for k in 0..=n_t {
            for i in 0..2 {
                let mine: Vec<&Pair> = all
                    .iter()
                    .filter(|p| p.k as usize == k && p.i as usize == i)
                    .collect();
                assert!(
                    mine.len() <= 2 * PAIRS_PER_POINT + 1,
                    "{k} {i}: {}",
                    mine.len()
                );
                for j in [k.wrapping_sub(1), k + 1] {
                    if j <= n_t {
                        assert!(mine.iter().any(|p| p.m as usize == j), "{k} {i} misses {j}");
                    }
                }
            }
        }
        let taken: std::collections::HashSet<Pair> = all.iter().copied().collect();
        let (again, _) = select(
            &kin,
            &members,
            &poses,
            margin,
            |_, _, _| 0.0,
            true,
            |p| taken.contains(&p),
            &mut || false,
        )
        .unwrap();
        assert!(again.iter().all(|p| !taken.contains(p)));
        assert!(!again.is_empty());
        let mut calls = 0;
        let stopped = select(
            &kin,
            &members,
            &poses,
            margin,
            |_, _, _| 0.0,
            true,
            |_| false,
            &mut || {
                calls += 1;
                calls > 3
            },
        );
        assert_eq!(stopped, Err(Stopped));
    }

    /// The square slide's stationary start has coinciding snapshots; once the effector turns
    /// between two steps, or the object moves under a resting effector, it has none.
    #[test]
    fn coinciding_snapshots_at_a_resting_start_only() {
        let problem = samples::square_slide(6);
        let members = members(&problem);
        let mut poses = vec![Pose::identity(); 7];
        assert!(coinciding_snapshots(&members, &poses));
        for (k, p) in poses.iter_mut().enumerate() {
            p.theta = 1e-3 * k as f64;
        }
        assert!(!coinciding_snapshots(&members, &poses));
        assert!(!all_snapshots_coincide(&members, &poses));
        let moving = samples::pickup(6);
        let rest = vec![moving.effector.start; 7];
        assert!(!coinciding_snapshots(&super::members(&moving), &rest));
    }

    /// Every snapshot coincides where the effector rigidly follows the object (the default
    /// start of a 3-DOF problem); one pose off and they no longer all do.
    #[test]
    fn all_snapshots_coincide_where_the_effector_follows_the_object() {
        let problem = samples::pickup(6);
        let members = members(&problem);
        let (start, inv0) = (problem.effector.start, problem.steps[0].pose.inverse());
        let following: Vec<Pose> = problem
            .steps
            .iter()
            .map(|s| s.pose.compose(&inv0).compose(&start))
            .collect();
        assert!(all_snapshots_coincide(&members, &following));
        let mut bent = following.clone();
        bent[3].theta += 1e-3;
        assert!(!all_snapshots_coincide(&members, &bent));
        assert!(coinciding_snapshots(&members, &bent));
        assert!(!all_snapshots_coincide(&members, &[start; 7]));
    }

    /// The pair row's gradient and Hessian against central differences over the six pose
    /// coordinates.
    #[test]
    fn pair_derivatives_match_differences() {
        let problem = samples::pickup(6);
        let kin = Kinematics::new(&problem);
        let members = members(&problem);
        let mut poses: Vec<Pose> = (0..=6)
            .map(|k| {
                Pose::new(
                    0.1 * k as f64,
                    -0.3 + 0.05 * k as f64,
                    0.2 - 0.07 * k as f64,
                )
            })
            .collect();
        let pair = Pair { k: 4, i: 0, m: 1 };
        let base = pair_eval(&kin, &members[1], pair, &poses, true);
        let h = 1e-6;
        for a in 0..6 {
            let (step, c) = if a < 3 { (1, a) } else { (4, a - 3) };
            let set = |p: &mut Pose, v: f64| match c {
                0 => p.x += v,
                1 => p.y += v,
                _ => p.theta += v,
            };
            set(&mut poses[step], h);
            let plus = pair_eval(&kin, &members[1], pair, &poses, false);
            set(&mut poses[step], -2.0 * h);
            let minus = pair_eval(&kin, &members[1], pair, &poses, false);
            set(&mut poses[step], h);
            let fd = (plus.value - minus.value) / (2.0 * h);
            let an = if a < 3 { base.d_j[a] } else { base.d_k[a - 3] };
            assert!((fd - an).abs() < 1e-6, "d/d{a}: {fd} vs {an}");
            let gp: Vec<f64> = plus.d_j.iter().chain(&plus.d_k).copied().collect();
            let gm: Vec<f64> = minus.d_j.iter().chain(&minus.d_k).copied().collect();
            for b in 0..6 {
                let fd2 = (gp[b] - gm[b]) / (2.0 * h);
                assert!(
                    (fd2 - base.hessian[b][a]).abs() < 1e-5,
                    "d2/d{b}d{a}: {fd2} vs {}",
                    base.hessian[b][a]
                );
            }
        }
    }
}
