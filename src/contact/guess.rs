//! The initial guess (what gets Ipopt going).
//!
//! Poses: the problem's `initial_guess` when given, otherwise the effector *following the
//! object*: `E[k] = (O[k] O[0]^{-1}) E[0]`, the object's rigid motion since step 0 applied to
//! the start pose, so that the contacts stay put in the effector frame as far as the allowed
//! DOFs permit; coordinates that may not move are reset to `start` (a projection on the
//! allowed DOFs), and `E[0] = start` when the start is fixed.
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

use crate::contact::kinematics::Kinematics;
use crate::contact::layout::{coord, set_coord, State};
use crate::contact::problem::ContactProblem;
use crate::geometry::Pose;

/// The allowed pose coordinates, ascending (0 = x, 1 = y, 2 = theta).
pub(crate) fn dof_list(problem: &ContactProblem) -> Vec<usize> {
    (0..3)
        .filter(|&c| problem.effector.dofs.allows(c))
        .collect()
}

/// The guessed poses (see the module docs); `None` when the problem's `initial_guess` has the
/// wrong length.
pub(crate) fn initial_poses(problem: &ContactProblem) -> Option<Vec<Pose>> {
    let n = problem.steps.len();
    let start = problem.effector.start;
    let dofs = dof_list(problem);
    let raw: Vec<Pose> = match &problem.solver.initial_guess {
        Some(g) if g.len() != n => return None,
        Some(g) => g.clone(),
        None => {
            let o0_inv = problem.steps[0].pose.inverse();
            problem
                .steps
                .iter()
                .map(|s| s.pose.compose(&o0_inv).compose(&start))
                .collect()
        }
    };
    Some(
        raw.iter()
            .enumerate()
            .map(|(k, g)| {
                let mut p = start;
                if k > 0 || !problem.effector.fix_start {
                    for &c in &dofs {
                        set_coord(&mut p, c, coord(g, c));
                    }
                }
                p
            })
            .collect(),
    )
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
