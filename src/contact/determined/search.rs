//! The search over every chain of continuity roots, when some step has several
//! ([`super::step_roots`]): depth first from the fixed start, each partial chain cut where it
//! already violates a necessary condition of Problem (2.3) by more than [`super::VERDICT_MARGIN`]
//! tolerances. A contact point inside one other snapshot is inside their union (the union's
//! SDF is the minimum over its members), so a point of step `k` inside the object of an
//! earlier step `j`, or a point of step `j` inside the object of step `k`, violates Eq. (2.2)
//! whatever the later steps; so does a speed excess (Eq. (2.3e)).

use super::{state_of, step_roots, Determination};
use crate::contact::kinematics::Kinematics;
use crate::contact::problem::ContactProblem;
use crate::geometry::polygon::signed_distance;
use crate::geometry::Pose;

/// The most partial chains the search visits before it says nothing.
const MAX_NODES: usize = 20_000;

/// Why the search ended without a verdict of its own.
enum Abort {
    Stopped,
    Says(Determination),
}

struct Search<'a> {
    problem: &'a ContactProblem,
    kin: &'a Kinematics,
    free: &'a [usize],
    nodes: usize,
    complete: Vec<Vec<Pose>>,
    /// The deepest dead end: its step and why.
    deepest: Option<(usize, String)>,
    stop: &'a mut dyn FnMut() -> bool,
}

/// The search (module docs): the one complete chain ([`Determination::Determined`]), the
/// verdict that every chain fails ([`Determination::NoMotion`]), or `Underdetermined` when
/// two complete chains exist or the search grows too large; `None` when `stop` fired.
pub(super) fn every_chain(
    problem: &ContactProblem,
    kin: &Kinematics,
    free: &[usize],
    stop: &mut dyn FnMut() -> bool,
) -> Option<Determination> {
    let mut s = Search {
        problem,
        kin,
        free,
        nodes: 0,
        complete: Vec::new(),
        deepest: None,
        stop,
    };
    let mut chain = vec![problem.effector.start];
    match s.extend(&mut chain) {
        Err(Abort::Stopped) => return None,
        Err(Abort::Says(d)) => return Some(d),
        Ok(()) => {}
    }
    Some(match s.complete.len() {
        0 => {
            let (step, why) = s
                .deepest
                .unwrap_or_else(|| (1, "no chain left the start".into()));
            Determination::NoMotion {
                step,
                chains: s.nodes,
                why,
            }
        }
        1 => Determination::Determined(state_of(problem, kin, free, s.complete.swap_remove(0))),
        _ => Determination::Underdetermined(
            "several motions meet continuity and the checked conditions".into(),
        ),
    })
}

impl Search<'_> {
    fn dead(&mut self, step: usize, why: String) {
        if self.deepest.as_ref().is_none_or(|(d, _)| step > *d) {
            self.deepest = Some((step, why));
        }
    }

    fn extend(&mut self, chain: &mut Vec<Pose>) -> Result<(), Abort> {
        let k = chain.len();
        if k == self.problem.steps.len() {
            self.complete.push(chain.clone());
            return if self.complete.len() > 1 {
                Err(Abort::Says(Determination::Underdetermined(
                    "several motions meet continuity and the checked conditions".into(),
                )))
            } else {
                Ok(())
            };
        }
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return Err(Abort::Says(Determination::Underdetermined(format!(
                "more than {MAX_NODES} chains of continuity roots"
            ))));
        }
        if (self.stop)() {
            return Err(Abort::Stopped);
        }
        let roots = match step_roots(self.problem, self.kin, self.free, chain[k - 1], k) {
            Ok(r) => r,
            Err(Determination::Inconsistent { step, residual }) => {
                self.dead(
                    step,
                    format!("no pose meets continuity there (residual at least {residual:.3e})"),
                );
                return Ok(());
            }
            Err(d) => return Err(Abort::Says(d)),
        };
        for e in roots {
            if let Some(why) = self.violation(chain, k, &e) {
                self.dead(k, why);
                continue;
            }
            chain.push(e);
            let r = self.extend(chain);
            chain.pop();
            r?;
        }
        Ok(())
    }

    /// A violation beyond the margin that the pose `e` at step `k` after `chain` makes certain.
    fn violation(&self, chain: &[Pose], k: usize, e: &Pose) -> Option<String> {
        let p = self.problem;
        let margin = super::VERDICT_MARGIN * p.solver.tolerance;
        let n_c = p.num_contacts();
        if let Some(v) = p
            .effector
            .max_speed
            .filter(|_| p.effector.dofs.x || p.effector.dofs.y)
        {
            let a = &chain[k - 1];
            let excess = (e.x - a.x).hypot(e.y - a.y) - p.steps[k].h * v;
            if excess > margin {
                return Some(format!(
                    "the speed limit (Eq. 2.3e) is exceeded by {excess:.3e}"
                ));
            }
        }
        // The depth of the effector-frame point of contact `i` at step `a` (pose `ea`) in the
        // object of step `b` (effector pose `eb`).
        let depth = |i: usize, a: usize, ea: &Pose, b: usize, eb: &Pose| {
            let local = self.kin.point_e(ea, i, a);
            let world = eb.transform_point(&local);
            let q = p.steps[b].pose.inverse_transform_point(&world);
            -signed_distance(p.steps[b].object.vertices(), &q)
        };
        for (j, ej) in chain.iter().enumerate() {
            for i in 0..n_c {
                let d = depth(i, k, e, j, ej);
                if d > margin {
                    return Some(format!(
                        "contact {i} at step {k} lies {d:.3e} inside the object of step {j} \
                         (Eq. 2.2)"
                    ));
                }
                let d = depth(i, j, ej, k, e);
                if d > margin {
                    return Some(format!(
                        "contact {i} at step {j} lies {d:.3e} inside the object of step {k} \
                         (Eq. 2.2)"
                    ));
                }
            }
        }
        None
    }
}
