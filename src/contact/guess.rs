//! The initial guess (what gets Ipopt going).
//!
//! Poses: the problem's `initial_guess` when given; otherwise the best of a few cheap
//! candidates, each a rigid motion applied to the start pose and projected on the allowed
//! DOFs (coordinates that may not move are reset to `start`; `E[0] = start` when the start is
//! fixed):
//!
//! 1. the effector *following the object*: `E[k] = (O[k] O[0]^{-1}) E[0]`, so that the
//!    contacts stay put in the effector frame as far as the allowed DOFs permit;
//! 2. for each contact `i`, the effector *following the contact frame* `F_i[k]` (origin the
//!    world contact point `w_i[k]`, x axis the world tangent `delta_i[k]`, its angle unwrapped
//!    along the steps): `E[k] = (F_i[k] F_i[0]^{-1}) E[0]`, so that contact `i`'s point and
//!    tangent stay put in the effector frame. When the contact lies on the object's convex
//!    hull with the tangent along a supporting line (an edge rolling or sliding on a profile,
//!    a vertex rocking), every snapshot lies on one side of the same line in `E` and touches
//!    it at the contact point: no contact point enters another snapshot;
//! 3. the effector at rest, `E[k] = start`;
//! 4. for each contact, and for all contacts together when `N_c > 1`, the effector *fitted to
//!    the contacts* ([`fitted_contacts`]): per step, the allowed coordinates that keep the
//!    contacts' points and tangents where they are in `E` at the start, by least squares. Where
//!    the DOFs cannot turn with a contact frame (candidate 2 projected loses it), a translating
//!    effector still keeps the point fixed in `E`, which meets continuity with `s_i[k] = 0`
//!    (roll seed 9 of the generated family: `solved` after 0 iterations from it, 2026-12-17).
//!
//! The first candidate is kept when it passes the exact check (after the projection below);
//! otherwise the candidates are ranked ([`ranked_starts`], the solve tries the next ones when
//! one ends with no feasible point, `crate::contact::driver`), first the one whose start
//! penetrates the object least (the largest `-phi[k](p_i^E[k])`
//! of Eq. (2.2), the exact union SDF, counted as 0 within the tolerance), then the one with the
//! smallest violation of every row (Eq. (2.1)-(2.3f)), the earlier one on a tie. Penetration
//! comes first because it is what the constraint-generation rounds recover from worst: a point
//! inside another snapshot must cross that snapshot's boundary through non-smooth rows, while
//! the obstacle, rate and continuity rows are smooth in the poses (measured on the generated
//! family, docs/benchmarks.md: ranking by the largest violation alone sent three cases whose
//! first candidate only violated obstacle or rate rows to a penetrating start they never left). Problems with more than [`MAX_CHECKED_STEPS`] steps keep the first
//! without a check (the exact check of many overlapping snapshots is not cheap).
//!
//! Path lengths: the least-squares solution of each continuity equation (2.1) for `s_i[k]`
//! given the poses, `s = (dp . m) / |m|^2` with `dp = p_i^E[k] - p_i^E[k-1]` and `m` the mean
//! tangent.
//!
//! Projection (on by default, [`crate::contact::SolveOptions::project_initial_guess`]): when
//! `N_d >= N_c` the reduced propagation of Sec. 2.4 turns the guess into a continuity-feasible
//! motion (free variables taken from the guess, the rest solved step by step). Ipopt then
//! starts on the continuity manifold and only has to deal with the inequalities and the cost;
//! with `N_d = N_c` (the cam) it starts at the unique continuity solution. If the propagation
//! fails, the raw guess is used.

use std::f64::consts::PI;
use std::sync::Arc;

use crate::contact::exact::exact_check;
use crate::contact::kinematics::Kinematics;
use crate::contact::layout::{coord, set_coord, ReducedLayout, ReducedOptions, State};
use crate::contact::problem::ContactProblem;
use crate::geometry::Pose;

/// The most steps (`N_t + 1`) for which the default guess is chosen among the candidates by
/// the exact check (module docs); beyond, the effector following the object.
pub(crate) const MAX_CHECKED_STEPS: usize = 201;

/// The allowed pose coordinates, ascending (0 = x, 1 = y, 2 = theta).
pub(crate) fn dof_list(problem: &ContactProblem) -> Vec<usize> {
    (0..3)
        .filter(|&c| problem.effector.dofs.allows(c))
        .collect()
}

/// `frames[k] frames[0]^{-1} start` for every step: the rigid motion of `frames` since step 0
/// applied to the start pose.
fn carried(frames: &[Pose], start: &Pose) -> Vec<Pose> {
    let inv0 = frames[0].inverse();
    frames
        .iter()
        .map(|f| f.compose(&inv0).compose(start))
        .collect()
}

/// The frames of contact `i` over the steps: origin `w_i[k]`, angle that of `delta_i[k]`,
/// unwrapped so that consecutive angles differ by at most `pi`.
fn contact_frames(kin: &Kinematics, i: usize) -> Vec<Pose> {
    let mut frames: Vec<Pose> = Vec::with_capacity(kin.n_t + 1);
    for k in 0..=kin.n_t {
        let (w, d) = (kin.w[k * kin.n_c + i], kin.delta[k * kin.n_c + i]);
        let raw = d.y.atan2(d.x);
        let theta = match frames.last() {
            Some(prev) => {
                let turn = (raw - prev.theta + PI).rem_euclid(2.0 * PI) - PI;
                prev.theta + turn
            }
            None => raw,
        };
        frames.push(Pose::new(w.x, w.y, theta));
    }
    frames
}

/// `raw` projected on the allowed DOFs (module docs).
fn projected(problem: &ContactProblem, dofs: &[usize], raw: &[Pose]) -> Vec<Pose> {
    let start = problem.effector.start;
    raw.iter()
        .enumerate()
        .map(|(k, g)| {
            let mut p = start;
            if k > 0 || !problem.effector.fix_start {
                for &c in dofs {
                    set_coord(&mut p, c, coord(g, c));
                }
            }
            p
        })
        .collect()
}

/// The state Ipopt would start from with these guessed poses: least-squares path lengths,
/// then (when `N_d >= N_c`) the reduced propagation with the default options.
fn start_state(problem: &ContactProblem, kin: &Arc<Kinematics>, poses: &[Pose]) -> State {
    let dofs = dof_list(problem);
    if dofs.len() >= kin.n_c {
        let e = &problem.effector;
        let made = ReducedLayout::new(
            kin.clone(),
            &dofs,
            e.start,
            e.fix_start,
            poses,
            &ReducedOptions::default(),
        );
        if let Ok((l, _)) = made {
            return l.state().clone();
        }
    }
    with_path_lengths(kin, poses.to_vec())
}

/// The guessed poses (see the module docs); `None` when the problem's `initial_guess` has the
/// wrong length.
pub(crate) fn initial_poses(problem: &ContactProblem) -> Option<Vec<Pose>> {
    ranked_starts(problem).map(|mut starts| starts.swap_remove(0))
}

/// The default start candidates, best first by the ranking of the module docs (the earlier
/// candidate on a tie); only the given guess (projected) when the problem has one, only the
/// first candidate when it passes the exact check or the problem has more than
/// [`MAX_CHECKED_STEPS`] steps. `None` when the problem's `initial_guess` has the wrong length.
pub(crate) fn ranked_starts(problem: &ContactProblem) -> Option<Vec<Vec<Pose>>> {
    let n = problem.steps.len();
    let start = problem.effector.start;
    let dofs = dof_list(problem);
    let following = match &problem.solver.initial_guess {
        Some(g) if g.len() != n => return None,
        Some(g) => return Some(vec![projected(problem, &dofs, g)]),
        None => {
            let objects: Vec<Pose> = problem.steps.iter().map(|s| s.pose).collect();
            projected(problem, &dofs, &carried(&objects, &start))
        }
    };
    if n > MAX_CHECKED_STEPS {
        return Some(vec![following]);
    }
    let kin = Arc::new(Kinematics::new(problem));
    let tol = problem.solver.tolerance;
    // (penetration counted as 0 within the tolerance, largest violation): compared in order.
    let violation = |poses: &[Pose]| {
        let state = start_state(problem, &kin, poses);
        let v = exact_check(problem, &kin, &state).violations;
        // A NaN (not known) ranks last.
        let known = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
        (known(v.non_penetration.max(tol)), known(v.max()))
    };
    let first = violation(&following);
    if first.1 <= tol {
        return Some(vec![following]);
    }
    let length = object_length(problem);
    let frames = (0..kin.n_c).map(|i| carried(&contact_frames(&kin, i), &start));
    let fitted = (0..kin.n_c)
        .map(|i| vec![i])
        .chain((kin.n_c > 1).then(|| (0..kin.n_c).collect()))
        .map(|contacts: Vec<usize>| fitted_contacts(problem, &kin, &dofs, &contacts, length));
    let others = frames
        .chain(std::iter::once(vec![start; n]))
        .map(|raw| projected(problem, &dofs, &raw))
        .chain(fitted);
    let mut ranked = vec![(first, following)];
    for poses in others {
        // A candidate equal to one already ranked (the contact frame of a contact fixed on
        // the object, following it) is not tried twice.
        if ranked.iter().any(|(_, p)| *p == poses) {
            continue;
        }
        ranked.push((violation(&poses), poses));
    }
    // Stable: the earlier candidate first on a tie.
    ranked.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
    Some(ranked.into_iter().map(|(_, p)| p).collect())
}

/// Half the largest vertex-to-vertex distance over the objects of the steps: the length that
/// weighs a tangent's misfit against a point's in [`fitted_contacts`].
fn object_length(problem: &ContactProblem) -> f64 {
    let mut d: f64 = 0.0;
    let mut seen: Vec<*const crate::geometry::Polygon> = Vec::new();
    for step in &problem.steps {
        let ptr = Arc::as_ptr(&step.object);
        if seen.contains(&ptr) {
            continue;
        }
        seen.push(ptr);
        let v = step.object.vertices();
        for (n, a) in v.iter().enumerate() {
            for b in &v[n + 1..] {
                d = d.max((a - b).norm());
            }
        }
    }
    0.5 * d
}

/// Gauss-Newton iterations per step of [`fitted_contacts`].
const FIT_ITERATIONS: usize = 8;

/// The effector that keeps the listed contacts where they start in its frame as well as the
/// allowed DOFs permit: step by step (from the previous step's pose), the pose minimizing
/// `sum_i |p_i^E[k] - p_i^E[0]|^2 + l^2 |d_i^E[k] - d_i^E[0]|^2` over the allowed coordinates
/// by Gauss-Newton (`l` the object's half diameter, [`object_length`]). With every DOF and one
/// contact it is the contact-frame candidate; where the DOFs cannot turn with the contact
/// frame, a point still fixed in `E` (a translating effector, `s_i[k] = 0`) meets continuity
/// (Eq. (2.1)) whatever the tangents, and lies on the boundary of every snapshot whose edge
/// passes through it (module docs).
fn fitted_contacts(
    problem: &ContactProblem,
    kin: &Kinematics,
    dofs: &[usize],
    contacts: &[usize],
    length: f64,
) -> Vec<Pose> {
    use nalgebra::{Matrix3, Vector3};
    let start = problem.effector.start;
    let targets: Vec<_> = contacts
        .iter()
        .map(|&i| (kin.point_e(&start, i, 0), kin.tangent_e(&start, i, 0)))
        .collect();
    let l2 = length * length;
    let mut poses = Vec::with_capacity(kin.n_t + 1);
    let mut pose = start;
    for k in 0..=kin.n_t {
        if k > 0 || !problem.effector.fix_start {
            for _ in 0..FIT_ITERATIONS {
                let (mut jtj, mut jtr) = (Matrix3::<f64>::zeros(), Vector3::<f64>::zeros());
                for (&i, (p0, d0)) in contacts.iter().zip(&targets) {
                    let rp = kin.point_e(&pose, i, k) - p0;
                    let jp = kin.point_e_jacobian(&pose, i, k);
                    let d = kin.tangent_e(&pose, i, k);
                    let rd = d - d0;
                    // d/dtheta of R(-theta) delta = -J d = (d_y, -d_x); no x, y dependence.
                    let jd_theta = nalgebra::Vector2::new(d.y, -d.x);
                    jtj += jp.transpose() * jp;
                    jtr += jp.transpose() * rp;
                    jtj[(2, 2)] += l2 * jd_theta.norm_squared();
                    jtr[2] += l2 * jd_theta.dot(&rd);
                }
                // Only the allowed coordinates move: the others' rows and columns are the
                // identity with a zero right-hand side.
                for c in 0..3 {
                    if !dofs.contains(&c) {
                        for r in 0..3 {
                            jtj[(c, r)] = 0.0;
                            jtj[(r, c)] = 0.0;
                        }
                        jtj[(c, c)] = 1.0;
                        jtr[c] = 0.0;
                    }
                }
                let Some(step) = jtj.try_inverse().map(|inv| -(inv * jtr)) else {
                    break;
                };
                if !step.iter().all(|v| v.is_finite()) {
                    break;
                }
                for &c in dofs {
                    let moved = coord(&pose, c) + step[c];
                    set_coord(&mut pose, c, moved);
                }
                if step.norm() <= 1e-12 * (1.0 + length) {
                    break;
                }
            }
        }
        poses.push(pose);
    }
    poses
}

/// The state of `poses` with least-squares path lengths.
pub(crate) fn with_path_lengths(kin: &Kinematics, poses: Vec<Pose>) -> State {
    let mut state = State::new(poses, kin.n_c);
    for k in 1..=kin.n_t {
        for i in 0..kin.n_c {
            let (a, b) = (&state.poses[k - 1], &state.poses[k]);
            let dp = kin.point_e(b, i, k) - kin.point_e(a, i, k - 1);
            let m = 0.5 * (kin.tangent_e(a, i, k - 1) + kin.tangent_e(b, i, k));
            let s = if m.norm_squared() > 1e-12 {
                dp.dot(&m) / m.norm_squared()
            } else {
                0.0
            };
            state.set_s(i, k, s);
        }
    }
    state
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::problem::DofSet;
    use crate::contact::samples;

    /// The sample problems with every DOF subset.
    fn variants() -> Vec<ContactProblem> {
        let mut out = Vec::new();
        for p in [
            samples::cam(12),
            samples::square_slide(10),
            samples::scoop_slide(10),
            samples::pickup(10),
        ] {
            for bits in 1..8u8 {
                let mut q = p.clone();
                q.effector.dofs = DofSet {
                    x: bits & 1 != 0,
                    y: bits & 2 != 0,
                    theta: bits & 4 != 0,
                };
                out.push(q);
            }
        }
        out
    }

    /// The ranking of the module docs at the start built from `poses`.
    fn rank(problem: &ContactProblem, poses: &[Pose]) -> (f64, f64) {
        let kin = Arc::new(Kinematics::new(problem));
        let v = exact_check(problem, &kin, &start_state(problem, &kin, poses)).violations;
        (v.non_penetration.max(problem.solver.tolerance), v.max())
    }

    #[test]
    fn the_default_guess_ranks_no_worse_than_following_the_object() {
        let mut replaced = 0;
        for p in variants() {
            let dofs = dof_list(&p);
            let objects: Vec<Pose> = p.steps.iter().map(|s| s.pose).collect();
            let following = projected(&p, &dofs, &carried(&objects, &p.effector.start));
            let chosen = initial_poses(&p).unwrap();
            let (f, c) = (rank(&p, &following), rank(&p, &chosen));
            if f.1 <= p.solver.tolerance {
                assert_eq!(chosen, following, "{:?}", p.effector.dofs);
            } else {
                assert!(c <= f, "{:?}: {c:?} against {f:?}", p.effector.dofs);
            }
            replaced += usize::from(chosen != following);
        }
        // Some variant starts better elsewhere than following the object.
        assert!(replaced > 0);
    }

    #[test]
    fn a_given_guess_is_only_projected_on_the_dofs() {
        let mut p = samples::square_slide(6);
        p.effector.dofs = DofSet {
            x: true,
            y: false,
            theta: false,
        };
        let given: Vec<Pose> = (0..p.steps.len())
            .map(|k| Pose::new(0.1 * k as f64, 5.0, 1.0))
            .collect();
        p.solver.initial_guess = Some(given.clone());
        let poses = initial_poses(&p).unwrap();
        let start = p.effector.start;
        for (k, (g, q)) in given.iter().zip(&poses).enumerate() {
            let x = if k == 0 && p.effector.fix_start {
                start.x
            } else {
                g.x
            };
            assert_eq!(*q, Pose::new(x, start.y, start.theta), "step {k}");
        }
        p.solver.initial_guess = Some(given[1..].to_vec());
        assert!(initial_poses(&p).is_none());
    }

    /// With both translations allowed a contact point stays where it starts in `E` (then
    /// `s_i[k] = 0` meets continuity, Eq. (2.1)); with every DOF and one contact the fit is the
    /// contact-frame candidate; coordinates that may not move keep the start's values.
    #[test]
    fn fitted_contacts_keep_the_contacts_put_as_the_dofs_allow() {
        let mut translating = 0;
        for p in variants() {
            let kin = Kinematics::new(&p);
            let dofs = dof_list(&p);
            let length = object_length(&p);
            assert!(length > 0.0);
            let poses = fitted_contacts(&p, &kin, &dofs, &[0], length);
            assert_eq!(poses.len(), p.steps.len());
            let start = p.effector.start;
            let p0 = kin.point_e(&start, 0, 0);
            for (k, e) in poses.iter().enumerate() {
                for c in (0..3).filter(|c| !dofs.contains(c)) {
                    assert_eq!(coord(e, c), coord(&start, c), "{dofs:?} step {k}");
                }
                if p.effector.dofs.x && p.effector.dofs.y {
                    let moved = (kin.point_e(e, 0, k) - p0).norm();
                    assert!(
                        moved <= 1e-9 * (1.0 + length),
                        "{dofs:?} step {k}: {moved:e}"
                    );
                }
            }
            if p.effector.dofs.x && p.effector.dofs.y {
                translating += 1;
                let state = with_path_lengths(&kin, poses.clone());
                let s_max = (1..=kin.n_t)
                    .map(|k| state.s(0, k).abs())
                    .fold(0.0, f64::max);
                assert!(s_max <= 1e-9 * (1.0 + length), "{dofs:?}: s {s_max:e}");
            }
            if dofs.len() == 3 {
                let frame = carried(&contact_frames(&kin, 0), &start);
                let fixed = projected(&p, &dofs, &frame);
                for (a, b) in poses.iter().zip(&fixed) {
                    assert!((a.x - b.x).abs() <= 1e-9 * (1.0 + length), "{a:?} {b:?}");
                    assert!((a.y - b.y).abs() <= 1e-9 * (1.0 + length), "{a:?} {b:?}");
                    assert!((a.theta - b.theta).abs() <= 1e-9, "{a:?} {b:?}");
                }
            }
        }
        assert!(translating >= 4);
    }

    #[test]
    fn contact_frames_unwrap_the_tangent_angle() {
        let p = samples::cam(40);
        let kin = Kinematics::new(&p);
        let frames = contact_frames(&kin, 0);
        for (k, f) in frames.iter().enumerate() {
            let d = kin.delta[k * kin.n_c];
            assert!((f.theta.cos() - d.x).abs() < 1e-12 && (f.theta.sin() - d.y).abs() < 1e-12);
            assert!((f.x - kin.w[k * kin.n_c].x).abs() < 1e-15);
        }
        for w in frames.windows(2) {
            assert!((w[1].theta - w[0].theta).abs() <= PI);
        }
    }
}
