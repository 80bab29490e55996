//! The contact solver's scaling in `N_t` (docs/benchmarks.md, "Scaling in N_t"): the square
//! slide (`contact::samples::square_slide`) generated at each `N_t` given on the command line
//! (default 20 50 100 200 400 1000 2000), one solve each, one line per `N_t`: status, NLP
//! variables, constraints, Jacobian non-zeros, pair rows, rounds, iterations, wall seconds,
//! seconds per iteration, the seconds inside effopt's callbacks (evaluations of the rows, the
//! costs and their derivatives) and outside Ipopt (set-up, pair selection, exact checks), `J_d`, and the Ipopt solves the iterations went to (one entry per
//! solve: its iterations, `+Nr` of them in Ipopt's restoration phase, and its wall seconds;
//! the edge-lines phase and each constraint-generation round are solves of their own; with
//! the LDLᵀ also its factorizations, milliseconds and delayed pivots per factorization, and
//! the largest front so far);
//! `--iterations N` caps each solve at `N` iterations, `--time-limit S` stops each `N_t`'s
//! solve `S` seconds after its start (`SolveOptions::stop`; the line then says `time_limit`),
//! and
//! `--ipopt NAME=VALUE` (repeatable) sets an Ipopt option on every solve (an integer, else a
//! number, else a string), to compare the linear solver's options; `--linear-solver NAME`
//! (`mumps`, `ldl` or `auto`, as `effopt solve` takes it) picks the linear solver; `--log`
//! sends Ipopt's own text (with `--ipopt print_level=5`) to stderr. Peak memory is measured
//! from outside, one `N_t` per process (`/usr/bin/time -v target/release/examples/bench_scale
//! 1000`), as `scripts/bench` does.

use std::time::Instant;

use effopt::contact::{samples, solve_with_costs, SolveOptions};
use effopt::nlp::linear_solver::{ldl_counters, LdlCounters};
use effopt::nlp::{IterationInfo, ObserverAction, OptionValue};

/// One Ipopt solve seen by the observer: iterations, of them in restoration, when it started.
struct SolveSeen {
    iterations: usize,
    restoration: usize,
    started: Instant,
    ended: Instant,
    /// The LDLᵀ library's counts when the solve started (`None` when it is not loaded).
    ldl: Option<LdlCounters>,
}

/// What the LDLᵀ did between `from` and `to`: factorizations, milliseconds and delayed pivots
/// per factorization, the largest front so far.
fn ldl_note(from: Option<LdlCounters>, to: Option<LdlCounters>) -> String {
    match (from, to) {
        (Some(a), Some(b)) if b.factorizations() > a.factorizations() => {
            let d = b.since(&a);
            let f = d.factorizations() as f64;
            format!(
                "; {} fact., {:.0} ms, {:.0} delayed each, front <= {}",
                d.factorizations(),
                d.nanos as f64 / f / 1e6,
                d.delayed as f64 / f,
                b.max_front
            )
        }
        _ => String::new(),
    }
}

/// The solves as `iterations[+Nr] (seconds)`, joined by `, `.
fn solves_column(solves: &[SolveSeen]) -> String {
    let end = ldl_counters();
    solves
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let next = solves.get(i + 1).map_or(end, |n| n.ldl);
            let r = if s.restoration > 0 {
                format!("+{}r", s.restoration)
            } else {
                String::new()
            };
            let secs = s.ended.duration_since(s.started).as_secs_f64();
            let ldl = ldl_note(s.ldl, next);
            format!("{}{r} ({secs:.1} s{ldl})", s.iterations)
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// `NAME=VALUE` as an Ipopt option: an integer, else a number, else a string.
fn ipopt_option(arg: &str) -> Option<(String, OptionValue)> {
    let (name, value) = arg.split_once('=')?;
    let value = if let Ok(v) = value.parse::<i32>() {
        OptionValue::Int(v)
    } else if let Ok(v) = value.parse::<f64>() {
        OptionValue::Num(v)
    } else {
        OptionValue::Str(value.to_owned())
    };
    Some((name.to_owned(), value))
}

fn main() {
    // `--iterations N` caps every solve (per-iteration time at sizes that do not converge
    // within the budget).
    let raw: Vec<String> = std::env::args().skip(1).collect();
    let cap = raw
        .iter()
        .position(|a| a == "--iterations")
        .and_then(|i| raw.get(i + 1))
        .and_then(|v| v.parse::<usize>().ok());
    let after = |i: usize, flag: &str| raw.get(i.wrapping_sub(1)).map(String::as_str) == Some(flag);
    let time_limit = raw
        .iter()
        .position(|a| a == "--time-limit")
        .and_then(|i| raw.get(i + 1))
        .and_then(|v| v.parse::<f64>().ok())
        .map(std::time::Duration::from_secs_f64);
    let ipopt: Vec<(String, OptionValue)> = raw
        .iter()
        .enumerate()
        .filter(|&(i, _)| after(i, "--ipopt"))
        .filter_map(|(_, a)| ipopt_option(a))
        .collect();
    let args: Vec<usize> = raw
        .iter()
        .enumerate()
        .filter(|&(i, _)| {
            !after(i, "--iterations")
                && !after(i, "--ipopt")
                && !after(i, "--linear-solver")
                && !after(i, "--time-limit")
        })
        .filter_map(|(_, a)| a.parse().ok())
        .collect();
    if let Some(choice) = raw
        .iter()
        .position(|a| a == "--linear-solver")
        .and_then(|i| raw.get(i + 1))
    {
        match choice.parse() {
            Ok(c) => effopt::nlp::linear_solver::set_default(c),
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(2);
            }
        }
    }
    if raw.iter().any(|a| a == "--log") {
        // Ipopt's own text (with `--ipopt print_level=5`) on stderr.
        effopt::nlp::set_log_sink(Some(std::sync::Arc::new(|line: &str| eprintln!("{line}"))));
    }
    let base = SolveOptions {
        ipopt,
        ..SolveOptions::default()
    };
    let sizes = if args.is_empty() {
        vec![20, 50, 100, 200, 400, 1000, 2000]
    } else {
        args
    };
    println!("| N_t | status | variables | constraints | Jacobian nnz | pair rows | rounds | iterations | wall s | s / iteration | callbacks s | outside Ipopt s | J_d | Ipopt solves |");
    println!("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for n_t in sizes {
        let mut problem = samples::square_slide(n_t);
        if let Some(cap) = cap {
            problem.solver.max_iterations = cap;
        }
        let started = Instant::now();
        let mut options = base.clone();
        options.stop.deadline = time_limit.map(|t| started + t);
        let mut solves: Vec<SolveSeen> = Vec::new();
        let mut observe = |info: &IterationInfo| {
            let now = Instant::now();
            // Ipopt numbers each solve's iterations from 0 (restoration iterations included).
            if info.iteration == 0 || solves.is_empty() {
                solves.push(SolveSeen {
                    iterations: 0,
                    restoration: 0,
                    started: now,
                    ended: now,
                    ldl: ldl_counters(),
                });
            }
            let last = solves.last_mut().expect("pushed above");
            if info.iteration > 0 {
                last.iterations += 1;
                last.restoration += usize::from(info.restoration);
            }
            last.ended = now;
            ObserverAction::Continue
        };
        let outcome = solve_with_costs(&problem, &options, Vec::new(), Some(&mut observe));
        match outcome {
            Ok(o) => {
                let wall = started.elapsed().as_secs_f64();
                let s = &o.solution;
                println!(
                    "| {n_t} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2e} | {:.2} | {:.2} | {:.6} | {} |",
                    s.status,
                    o.variables,
                    o.constraints,
                    o.jacobian_nonzeros,
                    o.pairs,
                    o.rounds,
                    s.iterations,
                    wall,
                    wall / s.iterations.max(1) as f64,
                    o.callback_seconds,
                    wall - o.ipopt_seconds,
                    s.objective,
                    solves_column(&solves),
                );
            }
            Err(e) => println!(
                "| {n_t} | error: {e} | | | | | | | {:.2} | | | | | |",
                started.elapsed().as_secs_f64()
            ),
        }
    }
}
