//! The exact check of a motion: every family's worst violation with the exact union signed
//! distance of Eq. (2.2) (`geometry::composite`), whatever rows the NLP used, and the exact
//! `phi[k](p_i^E[k])` values the costs are reported with.

use std::time::{Duration, Instant};

use crate::contact::budget::StopCheck;
use crate::contact::constraints::{
    continuity_violation, set_union_poses, union_composites, Violations,
};
use crate::contact::kinematics::Kinematics;
use crate::contact::layout::State;
use crate::contact::problem::ContactProblem;
use crate::geometry::composite::{merge_coinciding, Composite, SdfSettings};

/// The exact check of one state.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ExactCheck {
    /// The worst violation of each family.
    pub violations: Violations,
    /// `phi[k](p_i^E[k])` at `k * N_c + i`.
    pub phi: Vec<f64>,
}

impl ExactCheck {
    /// The contract's `max_violation` ([`Violations::max`]); NaN, "not known", for a check a
    /// stop cut short ([`unchecked`]).
    pub(crate) fn max_violation(&self) -> f64 {
        let v = &self.violations;
        if v.non_penetration.is_nan() || v.obstacles.is_nan() {
            f64::NAN
        } else {
            v.max()
        }
    }
}

/// A state whose exact check a stop cut short: the families whose check is linear in `N_t`
/// are computed (continuity, Eq. (2.1); rates, Eq. (2.3e-f)), non-penetration (Eq. (2.2)) and
/// the obstacles (Eq. (2.3d), when there are any) are NaN, and so is every
/// `phi[k](p_i^E[k])`: not known. [`ExactCheck::max_violation`] is then NaN.
pub(crate) fn unchecked(problem: &ContactProblem, kin: &Kinematics, state: &State) -> ExactCheck {
    let unknown = f64::NAN;
    ExactCheck {
        violations: Violations {
            continuity: continuity_violation(kin, state),
            non_penetration: unknown,
            obstacles: if problem.obstacles.is_empty() {
                0.0
            } else {
                unknown
            },
            rates: rate_violation(problem, state),
        },
        phi: vec![unknown; problem.steps.len() * problem.num_contacts()],
    }
}

/// The largest rate-limit excess (Eq. (2.3e), (2.3f)), 0 when every limit holds.
fn rate_violation(problem: &ContactProblem, state: &State) -> f64 {
    let dofs = problem.effector.dofs;
    let mut rates = 0.0f64;
    for k in 1..=problem.num_intervals() {
        let (a, b) = (&state.poses[k - 1], &state.poses[k]);
        let h = problem.steps[k].h;
        if let Some(s) = problem.effector.max_speed.filter(|_| dofs.x || dofs.y) {
            rates = rates.max((b.x - a.x).hypot(b.y - a.y) - h * s);
        }
        if let Some(w) = problem.effector.max_turn_rate.filter(|_| dofs.theta) {
            rates = rates.max((b.theta - a.theta).abs() - h * w);
        }
    }
    rates
}

/// Checks `state` against every row of Problem (2.3) with the exact union SDF.
pub(crate) fn exact_check(problem: &ContactProblem, kin: &Kinematics, state: &State) -> ExactCheck {
    match exact_check_until(problem, kin, state, &mut || false) {
        Some(c) => c,
        None => unreachable!("a poll that never stops stopped the check"),
    }
}

/// How long an exact check may still run once a solve's stop has fired: the points a stopped
/// solve found are still checked (Ipopt's last iterate is often the best one), but a check
/// slower than this (many overlapping snapshots) is abandoned.
pub(crate) const STOP_GRACE: Duration = Duration::from_millis(500);

/// [`exact_check_until`] polling `stop`: `None` when the check was still running
/// [`STOP_GRACE`] after the stop fired (before or during the check).
pub(crate) fn exact_check_stopping(
    problem: &ContactProblem,
    kin: &Kinematics,
    state: &State,
    stop: &StopCheck,
) -> Option<ExactCheck> {
    let mut grace: Option<Instant> = None;
    let mut poll = || {
        if grace.is_none() && stop.cause().is_some() {
            grace = Some(Instant::now() + STOP_GRACE);
        }
        grace.is_some_and(|g| Instant::now() >= g)
    };
    exact_check_until(problem, kin, state, &mut poll)
}

/// [`exact_check`], polling `stop` at every point and while a union's boundary is built (see
/// [`Composite::signed_distance_until`]): `None` as soon as it returns true.
pub(crate) fn exact_check_until(
    problem: &ContactProblem,
    kin: &Kinematics,
    state: &State,
    stop: &mut dyn FnMut() -> bool,
) -> Option<ExactCheck> {
    let n_t = problem.num_intervals();
    let n_c = problem.num_contacts();
    let n_obs = problem.obstacles.len();
    if stop() {
        return None;
    }
    let (mut objects, mut obstacles) = union_composites(problem, SdfSettings::default());
    set_union_poses(kin, state, &mut objects, obstacles.as_mut(), n_obs);
    // Coinciding snapshots (the effector following the object) merged: the same union, built
    // and queried in time linear in their number (see `geometry::composite::merge_coinciding`).
    let merged = |c: &Composite| Composite::new(merge_coinciding(c.members().to_vec()));
    let objects = merged(&objects);
    let obstacles = obstacles.as_ref().map(merged);
    let mut v = Violations {
        continuity: continuity_violation(kin, state),
        ..Violations::default()
    };
    let mut phi = Vec::with_capacity((n_t + 1) * n_c);
    for k in 0..=n_t {
        for i in 0..n_c {
            if stop() {
                return None;
            }
            let q = kin.point_e(&state.poses[k], i, k);
            let d = objects.signed_distance_until(&q, Some(k), stop)?.distance;
            v.non_penetration = v.non_penetration.max(-d);
            phi.push(d);
            if let Some(obs) = obstacles.as_ref() {
                let d = obs.signed_distance_until(&q, None, stop)?.distance;
                v.obstacles = v.obstacles.max(-d);
            }
        }
    }
    v.rates = rate_violation(problem, state);
    Some(ExactCheck { violations: v, phi })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::nlp::{ContactNlp, NlpSettings};
    use crate::contact::samples;
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    #[test]
    fn a_stopped_check_is_unknown_and_an_unstopped_one_is_the_check() {
        let p = samples::square_slide(30);
        let kin = Kinematics::new(&p);
        let mut nlp = ContactNlp::new(&p, &NlpSettings::default(), Vec::new()).unwrap();
        let x0 = nlp.initial_x().to_vec();
        nlp.evaluate(&x0).unwrap();
        let state = nlp.state().clone();
        let full = exact_check(&p, &kin, &state);
        let mut polls = 0;
        let polled = exact_check_until(&p, &kin, &state, &mut || {
            polls += 1;
            false
        });
        assert_eq!(polled.as_ref(), Some(&full));
        assert!(polls > 31 * 2, "{polls} polls");
        assert!(exact_check_until(&p, &kin, &state, &mut || true).is_none());
        // A stop that has fired leaves a quick check its grace to finish.
        let stop = StopCheck {
            flag: Some(Arc::new(AtomicBool::new(true))),
            deadline: None,
        };
        assert_eq!(
            exact_check_stopping(&p, &kin, &state, &stop),
            Some(full.clone())
        );
        // An unchecked state knows its linear families and nothing of phi.
        let u = unchecked(&p, &kin, &state);
        assert_eq!(u.violations.continuity, full.violations.continuity);
        assert_eq!(u.violations.rates, full.violations.rates);
        assert!(u.max_violation().is_nan() && u.violations.non_penetration.is_nan());
        assert!(u.phi.len() == full.phi.len() && u.phi.iter().all(|d| d.is_nan()));
        assert_eq!(full.max_violation(), full.violations.max());
    }
}
