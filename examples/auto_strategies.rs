//! Compares the strategies of drawing contact assignments in auto mode
//! ([`effopt::grasp::auto::Strategy`]) on the three grasp examples with every object
//! `contacts = "auto"` (`problems/grasp-*-auto.toml`): per example and strategy, the time of the
//! candidate screen, the runs done one after the other in this process (one core), the usable
//! runs, the distinct assignments the runs used and the best usable complete design (internal
//! units). docs/auto-contacts.md shows its output. Release mode:
//! `cargo run --release --example auto_strategies [STRATEGY ...] [EXAMPLE ...]` with
//! strategies `best`, `sample`, `ranked`, `rounds` (the outer loop of
//! [`effopt::grasp::auto::rounds`], elite of 3) and examples `compact`, `torque`, `nonconvex`
//! (all when none is named); `members` solves with `GraspSettings::member_rows` on, `held`
//! with `GraspSettings::hold_active_set` on (then a line per example and strategy counts the
//! held re-solves' verdicts, `effopt::grasp::multistart::HeldVerdict`); `unguarded` with `held`
//! leaves out the repeat with the validity rows (`GraspSettings::held_validity` off).

use std::collections::{BTreeMap, BTreeSet};
use std::time::Instant;

use effopt::grasp::auto::{self, Strategy};
use effopt::grasp::multistart::{self, HeldVerdict, MultistartSettings, RunOutcome};
use effopt::grasp::scale::Scale;
use effopt::io::{load_problem, Problem};
use effopt::nlp::Status;

fn main() {
    let wanted: Vec<String> = std::env::args().skip(1).collect();
    // `None`: the two-round outer loop.
    let strategies: Vec<(&str, Option<Strategy>)> = [
        ("best", Some(Strategy::Best)),
        ("sample", Some(Strategy::Sample)),
        ("ranked", Some(Strategy::Ranked)),
        ("rounds", None),
    ]
    .into_iter()
    .filter(|(n, _)| {
        !wanted
            .iter()
            .any(|w| ["best", "sample", "ranked", "rounds"].contains(&w.as_str()))
            || wanted.iter().any(|w| w == n)
    })
    .collect();
    let examples: Vec<&str> = ["compact", "torque", "nonconvex"]
        .into_iter()
        .filter(|n| {
            !wanted
                .iter()
                .any(|w| ["compact", "torque", "nonconvex"].contains(&w.as_str()))
                || wanted.iter().any(|w| w == n)
        })
        .collect();
    println!(
        "| example | strategy | runs | screen s | candidates per object | run s (1 core) \
         | usable runs | solved runs | assignments tried | best status | best cost | best run |"
    );
    println!("|---|---|---:|---:|---|---:|---:|---:|---:|---|---:|---:|");
    for example in examples {
        let name = format!("grasp-{example}-auto");
        let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let problem = match load_problem(&path) {
            Ok(Problem::Grasp(p)) => p,
            Ok(_) => panic!("{name} is not a grasp problem"),
            Err(e) => panic!("{e}"),
        };
        for (label, strategy) in &strategies {
            let mut settings = MultistartSettings::default();
            settings.auto.strategy = strategy.unwrap_or(Strategy::Sample);
            // `members`: one non-penetration row per contact and other object.
            settings.nlp.member_rows = wanted.iter().any(|w| w == "members");
            // `held`: the re-solve with the grasp QPs' active sets held.
            settings.nlp.hold_active_set = wanted.iter().any(|w| w == "held");
            settings.nlp.held_validity = !wanted.iter().any(|w| w == "unguarded");
            let clock = Instant::now();
            let internal = Scale::of(&problem).to_internal(&problem);
            let plan = auto::plan(&internal, &settings.auto);
            let screen = clock.elapsed().as_secs_f64();
            let counts: Vec<String> = plan
                .objects
                .iter()
                .map(|c| c.as_ref().map_or(0, Vec::len).to_string())
                .collect();
            let outcomes: Vec<RunOutcome> = match strategy {
                Some(_) => (0..problem.restarts)
                    .map(|r| multistart::run(&problem, r, &settings))
                    .collect(),
                None => auto::rounds::design_in_rounds(&problem, &settings, 3),
            };
            let solved = outcomes
                .iter()
                .filter(|o| o.is_complete() && o.status == Status::Solved)
                .count();
            let seconds: f64 = outcomes.iter().map(|o| o.seconds).sum();
            let usable = outcomes.iter().filter(|o| o.is_complete()).count();
            let tried: BTreeSet<String> = outcomes
                .iter()
                .map(|o| {
                    let c: Vec<_> = o.grasps.iter().map(|g| g.contacts.clone()).collect();
                    format!("{c:?}")
                })
                .collect();
            let mut verdicts: BTreeMap<String, (usize, usize)> = BTreeMap::new();
            for h in outcomes.iter().filter_map(|o| o.held.as_ref()) {
                let name = match &h.verdict {
                    HeldVerdict::NotConverged { ipopt, .. } => format!("not_converged ({ipopt})"),
                    HeldVerdict::QpFails { object, .. } => format!("qp_fails (object {object})"),
                    HeldVerdict::Accepted { round } => format!("accepted (held solve {round})"),
                    other => format!("{other:?}"),
                };
                let e = verdicts.entry(name).or_default();
                e.0 += 1;
                e.1 += h.iterations;
            }
            let verdicts: Vec<String> = verdicts
                .iter()
                .map(|(k, (n, it))| format!("{k}: {n} ({it} iterations)"))
                .collect();
            let cheapest_solved = outcomes
                .iter()
                .filter(|o| o.is_complete() && o.status == Status::Solved)
                .filter_map(|o| o.cost.map(|c| (c, o.run)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let best = multistart::best(outcomes, 1);
            let (status, cost, run) = best
                .first()
                .filter(|o| o.is_complete())
                .map(|o| {
                    (
                        o.status.to_string(),
                        format!("{:.4}", o.cost.unwrap_or(f64::NAN)),
                        o.run.to_string(),
                    )
                })
                .unwrap_or(("none".into(), "-".into(), "-".into()));
            println!(
                "| {name} | {label} | {} | {screen:.2} | {} | {seconds:.1} | {usable} | {solved} \
                 | {} | {status} | {cost} | {run} |",
                problem.restarts,
                counts.join(", "),
                tried.len()
            );
            if let Some((c, r)) = cheapest_solved {
                println!("cheapest solved design of {name} / {label}: {c:.4} (run {r})");
            }
            if !verdicts.is_empty() {
                println!(
                    "held re-solves of {name} / {label}: {}",
                    verdicts.join("; ")
                );
            }
        }
    }
}
