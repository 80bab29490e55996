//! Times the gripper robustness Monte Carlo: `cargo run --release --example bench_robustness
//! -- PROBLEM SOLUTION [SAMPLES] [THREADS]` (defaults 10000 samples, 2 threads) on the best
//! design of SOLUTION (`effopt solve` output), with the default perturbations.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use effopt::grasp::robustness::{robustness, RobustnessSettings};
use effopt::grasp::solution::GraspSolution;
use effopt::io::{load_problem, Problem};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        return Err("usage: bench_robustness PROBLEM SOLUTION [SAMPLES] [THREADS]".into());
    }
    let Problem::Grasp(problem) = load_problem(&args[1])? else {
        return Err("not a grasp problem".into());
    };
    let solution: GraspSolution = serde_json::from_str(&std::fs::read_to_string(&args[2])?)?;
    let design = solution.solutions.first().ok_or("no design")?;
    let samples: usize = args.get(3).map_or(Ok(10_000), |s| s.parse())?;
    let threads: usize = args.get(4).map_or(Ok(2), |s| s.parse())?;
    let start = Instant::now();
    let report = robustness(
        &problem,
        design,
        &RobustnessSettings::default(),
        samples,
        1,
        threads,
        &AtomicBool::new(false),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "{} objects, {samples} samples, {threads} threads: {seconds:.2} s ({:.1} us per object-sample); all-objects success {:.3}",
        problem.objects.len(),
        1e6 * seconds / (samples * problem.objects.len()) as f64,
        report.all_objects.probability
    );
    Ok(())
}
