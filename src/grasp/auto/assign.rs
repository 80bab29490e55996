//! The assignment of each run (module docs of [`super`], step 2) and the problem it makes.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::AutoPlan;
use crate::grasp::problem::{EdgeContact, GraspProblem, Jaw};
use crate::grasp::solution::{AssignedContact, GraspRecord};

/// How the runs of the multi-start draw their assignments (docs/auto-contacts.md compares
/// them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Strategy {
    /// Every run uses each object's best-screened candidate: the discrete choice is left to
    /// the screen alone.
    Best,
    /// Run 0 uses the best-screened candidates; every other run draws each object's
    /// candidate uniformly from the kept ones.
    Sample,
    /// As `Sample`, with candidate `i` (0 = best screened) drawn with weight `1 / (i + 1)`.
    Ranked,
}

/// The random generator of run `run`'s assignment (a stream apart from the start's,
/// [`crate::grasp::multistart::run_rng`], so hand-placed problems keep their starts).
pub fn assignment_rng(seed: u64, run: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&(run as u64).to_le_bytes());
    bytes[16..24].copy_from_slice(b"effoptAu");
    ChaCha8Rng::from_seed(bytes)
}

/// The candidate index of each auto object for run `run` (`None` for hand-placed objects and
/// for objects without candidates); deterministic in `(seed, run)`.
pub fn assign(plan: &AutoPlan, seed: u64, run: usize, strategy: Strategy) -> Vec<Option<usize>> {
    let mut rng = assignment_rng(seed, run);
    plan.objects
        .iter()
        .map(|c| {
            let n = c.as_ref()?.len();
            if n == 0 {
                return None;
            }
            Some(match strategy {
                Strategy::Best => 0,
                _ if run == 0 => 0,
                Strategy::Sample => rng.random_range(0..n),
                Strategy::Ranked => {
                    let total: f64 = (0..n).map(|i| 1.0 / (i + 1) as f64).sum();
                    let mut x = rng.random::<f64>() * total;
                    let mut pick = n - 1;
                    for i in 0..n {
                        x -= 1.0 / (i + 1) as f64;
                        if x < 0.0 {
                            pick = i;
                            break;
                        }
                    }
                    pick
                }
            })
        })
        .collect()
}

/// `problem` with the chosen candidates' contacts on its auto objects (their `t` left to the
/// start: `t_given` false); `choice` from [`assign`]. Objects without a choice are unchanged.
pub fn resolve(problem: &GraspProblem, plan: &AutoPlan, choice: &[Option<usize>]) -> GraspProblem {
    let mut p = problem.clone();
    for ((o, c), cands) in p.objects.iter_mut().zip(choice).zip(&plan.objects) {
        if let (Some(i), Some(cands)) = (c, cands) {
            if let Some(cand) = cands.get(*i) {
                o.object.contacts = cand.contacts.clone();
                o.t_given = vec![false; cand.contacts.len()];
            }
        }
    }
    p
}

/// The contacts of `problem`'s auto objects as a design records them
/// ([`GraspRecord::contacts`]): `problem` with them filled in (their `t` from the record).
///
/// # Errors
/// Why the records do not fit: a missing assignment for an auto object, an edge or jaw out of
/// range, counts per jaw other than the file's, or a record count that differs.
pub fn resolve_recorded(
    problem: &GraspProblem,
    records: &[GraspRecord],
) -> Result<GraspProblem, String> {
    let mut p = problem.clone();
    if records.len() != p.objects.len() {
        return Err(format!(
            "the design has {} grasps but the problem has {} objects",
            records.len(),
            p.objects.len()
        ));
    }
    for (k, (o, r)) in p.objects.iter_mut().zip(records).enumerate() {
        let Some(auto) = o.auto else { continue };
        let Some(list) = &r.contacts else {
            return Err(format!(
                "object {k} chooses its contacts (`auto`) but the design records none"
            ));
        };
        let n = o.object.vertices_as_written.len();
        let mut per_jaw = [0usize; 2];
        let mut contacts = Vec::with_capacity(list.len());
        for (i, &AssignedContact { edge, jaw }) in list.iter().enumerate() {
            if edge >= n || jaw > 1 {
                return Err(format!(
                    "object {k}: recorded contact {i} (edge {edge}, jaw {jaw}) is out of range"
                ));
            }
            per_jaw[jaw] += 1;
            contacts.push(EdgeContact {
                edge,
                t: r.t.get(i).copied().unwrap_or(0.5),
                jaw: if jaw == 0 { Jaw::Zero } else { Jaw::One },
            });
        }
        if per_jaw != auto.per_jaw {
            return Err(format!(
                "object {k}: the design records {per_jaw:?} contacts per jaw, the file asks for {:?}",
                auto.per_jaw
            ));
        }
        o.t_given = vec![true; contacts.len()];
        o.object.contacts = contacts;
    }
    Ok(p)
}

/// The record of object `o`'s contacts in `problem` when it is an auto object.
pub fn recorded(problem: &GraspProblem, o: usize) -> Option<Vec<AssignedContact>> {
    let d = problem.objects.get(o)?;
    d.auto?;
    Some(
        d.object
            .contacts
            .iter()
            .map(|c| AssignedContact {
                edge: c.edge,
                jaw: c.jaw.index(),
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grasp::auto::Candidate;
    use proptest::prelude::{prop_assert, prop_assert_eq, proptest};

    fn plan(counts: &[Option<usize>]) -> AutoPlan {
        let cand = Candidate {
            contacts: Vec::new(),
            quality: 1.0,
            theta: 0.0,
        };
        AutoPlan {
            objects: counts
                .iter()
                .map(|c| c.map(|n| vec![cand.clone(); n]))
                .collect(),
        }
    }

    proptest! {
        /// An assignment depends on (seed, run) only, picks a kept candidate of every auto
        /// object that has one and nothing for the others; run 0 and `Best` take the best.
        #[test]
        fn assignments_are_deterministic_and_in_range(
            seed in 0u64..1000,
            run in 0usize..500,
            counts in proptest::collection::vec(proptest::option::of(0usize..9), 1..6),
        ) {
            let p = plan(&counts);
            for strategy in [Strategy::Best, Strategy::Sample, Strategy::Ranked] {
                let a = assign(&p, seed, run, strategy);
                prop_assert_eq!(&a, &assign(&p, seed, run, strategy));
                for (c, n) in a.iter().zip(&counts) {
                    match (c, n) {
                        (Some(i), Some(n)) => prop_assert!(i < n),
                        (None, Some(n)) => prop_assert_eq!(*n, 0),
                        (None, None) => {}
                        (Some(_), None) => prop_assert!(false, "a choice for a hand-placed object"),
                    }
                    if strategy == Strategy::Best || run == 0 {
                        prop_assert!(c.is_none_or(|i| i == 0));
                    }
                }
            }
        }
    }

    #[test]
    fn sampling_reaches_every_kept_candidate() {
        let p = plan(&[Some(8)]);
        let seen: std::collections::BTreeSet<usize> = (0..200)
            .filter_map(|r| assign(&p, 1, r, Strategy::Sample)[0])
            .collect();
        assert_eq!(seen.len(), 8);
    }
}
