//! Prints the benchmark table of the contact examples (issue: one row per example, then the
//! cam and the square slide at growing N_t): N_t, variables, constraints, iterations, wall
//! seconds, seconds per iteration, and the share of time inside our callbacks versus inside
//! Ipopt. Run by `scripts/bench` in release mode; one solve at a time, one core.

use std::path::Path;
use std::time::Instant;

use effopt::contact::{samples, solve_with_costs, ContactProblem, SolveOptions};
use effopt::io::{load_problem, Problem};

fn row(name: &str, problem: &ContactProblem) {
    let started = Instant::now();
    match solve_with_costs(problem, &SolveOptions::default(), Vec::new(), None) {
        Ok(o) => {
            let wall = started.elapsed().as_secs_f64();
            let s = &o.solution;
            let per_iter = if s.iterations > 0 { wall / s.iterations as f64 } else { f64::NAN };
            let ours = 100.0 * o.callback_seconds / o.ipopt_seconds.max(1e-12);
            println!(
                "| {name} | {} | {} | {} | {} | {} | {} | {:.3} | {:.2e} | {:.0}% | {:.0}% | {:.1e} |",
                problem.num_intervals(),
                s.status,
                format!("{:?}", o.parameterization).to_lowercase(),
                o.variables,
                o.constraints,
                s.iterations,
                wall,
                per_iter,
                ours,
                100.0 - ours,
                s.max_violation,
            );
        }
        Err(e) => println!("| {name} | error: {e} |"),
    }
}

fn main() {
    println!("| problem | N_t | status | parameterization | variables | constraints | iterations | wall s | s / iteration | our callbacks | inside Ipopt | max violation |");
    println!("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let examples = [
        "cam", "square-slide", "pickup-1", "pickup-2", "pickup-3", "jar-1", "jar-2", "screwdriver",
    ];
    for name in examples {
        let path = Path::new("problems").join(format!("{name}.toml"));
        match load_problem(&path) {
            Ok(Problem::Contact(p)) => row(name, &p),
            Ok(_) => println!("| {name} | not a contact problem |"),
            Err(e) => println!("| {name} | {e} |"),
        }
    }
    for n_t in [50, 100, 200, 400] {
        row("cam (scaling)", &samples::cam(n_t));
    }
    for n_t in [50, 100, 200, 400] {
        row("square slide (scaling)", &samples::square_slide(n_t));
    }
}
