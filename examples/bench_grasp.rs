//! Prints the benchmark table of the grasp examples (thesis Table 3.1's run counts): per
//! example, the runs done one after the other in this process (one core), runs per second,
//! the median and slowest run, Ipopt iterations per run, the share of run time inside the
//! grasp QPs and inside the swept signed distances, solved and feasible runs and the best cost
//! of a usable complete design (internal units). The wall
//! time of the whole multi-start on every core is measured by `scripts/bench` through
//! `effopt solve --jobs N`. Run by `scripts/bench` in release mode.

use effopt::grasp::multistart::{self, MultistartSettings, RunOutcome};
use effopt::io::{load_problem, Problem};
use effopt::nlp::Status;

fn main() {
    let settings = MultistartSettings::default();
    println!(
        "| example | runs | runs / s (1 core) | median run s | slowest run s | mean iterations \
         | QP share | geometry share | solved runs | feasible runs | best cost |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for name in ["grasp-compact", "grasp-torque", "grasp-nonconvex"] {
        let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let problem = match load_problem(&path) {
            Ok(Problem::Grasp(p)) => p,
            Ok(_) => panic!("{name} is not a grasp problem"),
            Err(e) => panic!("{e}"),
        };
        let outcomes: Vec<RunOutcome> = (0..problem.restarts)
            .map(|r| multistart::run(&problem, r, &settings))
            .collect();
        let total: f64 = outcomes.iter().map(|o| o.seconds).sum();
        let mut seconds: Vec<f64> = outcomes.iter().map(|o| o.seconds).collect();
        seconds.sort_by(f64::total_cmp);
        let n = outcomes.len();
        let iterations = outcomes.iter().map(|o| o.iterations).sum::<usize>() as f64 / n as f64;
        let qp: f64 = outcomes.iter().map(|o| o.qp_seconds).sum();
        let geometry: f64 = outcomes.iter().map(|o| o.geometry_seconds).sum();
        let count = |w: Status| outcomes.iter().filter(|o| o.status == w).count();
        let (solved, feasible) = (count(Status::Solved), count(Status::Feasible));
        let best = outcomes
            .iter()
            .filter(|o| o.is_complete())
            .filter_map(|o| o.cost)
            .fold(f64::INFINITY, f64::min);
        println!(
            "| {name} | {n} | {:.2} | {:.3} | {:.2} | {iterations:.0} | {:.0}% | {:.0}% | {solved} | {feasible} | {best:.4} |",
            n as f64 / total,
            seconds[n / 2],
            seconds[n - 1],
            100.0 * qp / total,
            100.0 * geometry / total,
        );
    }
}
