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
//! 3. the effector at rest, `E[k] = start`.
//!
//! The first candidate is kept when it passes the exact check (after the projection below);
//! otherwise the one whose start penetrates the object least (the largest `-phi[k](p_i^E[k])`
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
    let n = problem.steps.len();
    let start = problem.effector.start;
    let dofs = dof_list(problem);
    let following = match &problem.solver.initial_guess {
        Some(g) if g.len() != n => return None,
        Some(g) => return Some(projected(problem, &dofs, g)),
        None => {
            let objects: Vec<Pose> = problem.steps.iter().map(|s| s.pose).collect();
            projected(problem, &dofs, &carried(&objects, &start))
        }
    };
    if n > MAX_CHECKED_STEPS {
        return Some(following);
    }
    let kin = Arc::new(Kinematics::new(problem));
    let tol = problem.solver.tolerance;
    // (penetration counted as 0 within the tolerance, largest violation): compared in order.
    let violation = |poses: &[Pose]| {
        let state = start_state(problem, &kin, poses);
        let v = exact_check(problem, &kin, &state).violations;
        (v.non_penetration.max(tol), v.max())
    };
    let mut best_violation = violation(&following);
    if best_violation.1 <= tol {
        return Some(following);
    }
    let mut best = following;
    let others = (0..kin.n_c)
        .map(|i| carried(&contact_frames(&kin, i), &start))
        .chain(std::iter::once(vec![start; n]));
    for raw in others {
        let poses = projected(problem, &dofs, &raw);
        let v = violation(&poses);
        if v < best_violation {
            (best, best_violation) = (poses, v);
        }
    }
    Some(best)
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
