//! An outer loop over assignments (issue #17 item 4): a first round of runs samples
//! assignments ([`super::Strategy::Sample`]), a second round spends the remaining runs on the
//! best assignments the first round found.
//!
//! The round boundary and the first round's assignments depend on the run count, the seed and
//! the run index only; the second round's depend on the first round's outcomes. So a process
//! that runs every run of the first round (the in-process [`design_in_rounds`]) computes the
//! same plan however it is split later, but shards that run disjoint subsets of the first
//! round would each see a part of it: sharded rounds need a merge step between the rounds
//! (docs/auto-contacts.md), which the command line does not make.

use super::{assign, AutoPlan, Strategy};
use crate::grasp::cost::file_cost_terms;
use crate::grasp::multistart::{self, MultistartSettings, RunOutcome};
use crate::grasp::problem::GraspProblem;
use crate::grasp::scale::Scale;
use crate::grasp::solution::AssignedContact;

/// How many runs of `runs` the first round does: a third, at least one.
pub fn first_round(runs: usize) -> usize {
    runs.div_ceil(3).clamp(1, runs.max(1))
}

/// The assignments (candidate index per object, [`assign`]'s form) the second round uses:
/// those of the cheapest usable complete outcomes of `first`, distinct, best first, at most
/// `elite`; empty when no outcome is usable. An outcome's assignment is read back from the
/// contacts it records against `plan`'s candidates.
pub fn elite_assignments(
    plan: &AutoPlan,
    first: &[RunOutcome],
    elite: usize,
) -> Vec<Vec<Option<usize>>> {
    let mut usable: Vec<&RunOutcome> = first.iter().filter(|o| o.is_complete()).collect();
    usable.sort_by(|a, b| {
        let (ka, kb) = (a.order_key(), b.order_key());
        ka.1.total_cmp(&kb.1).then(ka.2.cmp(&kb.2))
    });
    let mut out: Vec<Vec<Option<usize>>> = Vec::new();
    for o in usable {
        if out.len() == elite {
            break;
        }
        let Some(choice) = assignment_of(plan, o) else {
            continue;
        };
        if !out.contains(&choice) {
            out.push(choice);
        }
    }
    out
}

/// The candidate index of each auto object that outcome `o` used (`None` for hand-placed
/// objects); `None` when a recorded assignment is not among the plan's candidates.
pub fn assignment_of(plan: &AutoPlan, o: &RunOutcome) -> Option<Vec<Option<usize>>> {
    plan.objects
        .iter()
        .enumerate()
        .map(|(k, cands)| {
            let Some(cands) = cands else {
                return Some(None);
            };
            let recorded: &[AssignedContact] = o.grasps.get(k)?.contacts.as_deref()?;
            let i = cands.iter().position(|c| {
                c.contacts.len() == recorded.len()
                    && c.contacts
                        .iter()
                        .zip(recorded)
                        .all(|(a, b)| a.edge == b.edge && a.jaw.index() == b.jaw)
            })?;
            Some(Some(i))
        })
        .collect()
}

/// The assignment of run `run` of `runs`: in the first round ([`first_round`]) the sampled
/// one ([`assign`] with [`Strategy::Sample`]); in the second round the elite assignments in
/// turn (run `first + j` takes `elite[j % elite.len()]`), or the sampled one when the first
/// round found no usable design.
pub fn round_assignment(
    plan: &AutoPlan,
    seed: u64,
    runs: usize,
    run: usize,
    elite: &[Vec<Option<usize>>],
) -> Vec<Option<usize>> {
    let first = first_round(runs);
    if run < first || elite.is_empty() {
        return assign(plan, seed, run, Strategy::Sample);
    }
    elite[(run - first) % elite.len()].clone()
}

/// Every run of `problem` (its `restarts`) in this process, in two rounds: the first round's
/// runs, then the elite ([`elite_assignments`], at most `elite`) of the first round spread
/// over the remaining runs. Run `r`'s start is the multi-start's run `r` with the round's
/// assignment ([`multistart::run_assigned`]). The outcomes in run order.
pub fn design_in_rounds(
    problem: &GraspProblem,
    settings: &MultistartSettings,
    elite: usize,
) -> Vec<RunOutcome> {
    let runs = problem.restarts;
    let internal = Scale::of(problem).to_internal(problem);
    let plan = super::plan(&internal, &settings.auto);
    let one = |run: usize, best: &[Vec<Option<usize>>]| {
        let choice = round_assignment(&plan, problem.seed, runs, run, best);
        multistart::run_assigned(problem, run, settings, file_cost_terms(problem), &choice)
    };
    let first = first_round(runs).min(runs);
    let mut outcomes: Vec<RunOutcome> = (0..first).map(|r| one(r, &[])).collect();
    let best = elite_assignments(&plan, &outcomes, elite);
    outcomes.extend((first..runs).map(|r| one(r, &best)));
    outcomes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::auto::Candidate;
    use crate::grasp::problem::{EdgeContact, Jaw};
    use crate::grasp::solution::GraspRecord;

    fn candidate(edges: [usize; 2]) -> Candidate {
        Candidate {
            contacts: vec![
                EdgeContact {
                    edge: edges[0],
                    t: 0.5,
                    jaw: Jaw::Zero,
                },
                EdgeContact {
                    edge: edges[1],
                    t: 0.5,
                    jaw: Jaw::One,
                },
            ],
            quality: 1.0,
            theta: 0.0,
        }
    }

    fn outcome(run: usize, cost: f64, edges: [usize; 2]) -> RunOutcome {
        let mut o = RunOutcome::failed_without_problem(run, "test");
        o.status = crate::nlp::Status::Feasible;
        o.failure = None;
        o.cost = Some(cost);
        o.jaws = Some([Vec::new(), Vec::new()]);
        o.grasps = vec![GraspRecord {
            effector: crate::geometry::Pose::default(),
            opening: 1.0,
            t: vec![0.5, 0.5],
            quality: None,
            contacts: Some(vec![
                AssignedContact {
                    edge: edges[0],
                    jaw: 0,
                },
                AssignedContact {
                    edge: edges[1],
                    jaw: 1,
                },
            ]),
        }];
        o
    }

    #[test]
    fn the_second_round_takes_the_cheapest_distinct_assignments_in_turn() {
        let plan = AutoPlan {
            objects: vec![Some(vec![
                candidate([3, 1]),
                candidate([0, 2]),
                candidate([1, 3]),
            ])],
        };
        let first = vec![
            outcome(0, 5.0, [3, 1]),
            outcome(1, 2.0, [1, 3]),
            outcome(2, 3.0, [1, 3]),
            outcome(3, 4.0, [0, 2]),
            // Contacts that are no candidate are not an assignment.
            outcome(4, 1.0, [2, 0]),
        ];
        let elite = elite_assignments(&plan, &first, 2);
        assert_eq!(elite, vec![vec![Some(2)], vec![Some(1)]]);
        let runs = 12;
        assert_eq!(first_round(runs), 4);
        assert_eq!(round_assignment(&plan, 1, runs, 4, &elite), vec![Some(2)]);
        assert_eq!(round_assignment(&plan, 1, runs, 5, &elite), vec![Some(1)]);
        assert_eq!(round_assignment(&plan, 1, runs, 6, &elite), vec![Some(2)]);
        // The first round samples, run 0 the best-screened candidate.
        assert_eq!(round_assignment(&plan, 1, runs, 0, &elite), vec![Some(0)]);
        assert_eq!(
            round_assignment(&plan, 1, runs, 3, &elite),
            assign(&plan, 1, 3, Strategy::Sample)
        );
        // Without a usable first round the second samples too.
        assert_eq!(
            round_assignment(&plan, 1, runs, 7, &[]),
            assign(&plan, 1, 7, Strategy::Sample)
        );
    }

    #[test]
    fn the_first_round_is_a_third_of_the_runs() {
        assert_eq!(first_round(1), 1);
        assert_eq!(first_round(20), 7);
        assert_eq!(first_round(195), 65);
        assert_eq!(first_round(90), 30);
    }
}
