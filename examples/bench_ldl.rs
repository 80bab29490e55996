//! Per-iteration time of the contact examples with each linear solver, in the same run: MUMPS
//! and effopt's LDLᵀ (`ffi/ldl/`, through Ipopt's MA27 interface). One row per problem and
//! solver: N_t, NLP size, status, iterations, wall seconds, wall and CPU seconds per iteration,
//! cost; then the per-iteration ratio MUMPS / LDLᵀ. Run by `scripts/bench` in release mode,
//! one solve at a time. Each example is solved `--repeat R` times (default 3) and the fastest kept; the
//! square slide at the N_t of `--scaling A,B,..` (default 50,100,200) once, at most `--max-iter K`
//! iterations; `--scaling-only` skips the examples, `--fixed-only` runs only the square slide at
//! N_t = 20 in each fixed parameterization (then the scaling rows). The LDLᵀ rows add the
//! library's counts over the solve: factorizations (Ipopt's inertia correction may factorize
//! several times per iteration), seconds per factorization, delayed pivots per factorization,
//! largest front. `EFFOPT_LDL_DENSE_MAX` (read by the library) moves the size at which the LDLᵀ
//! leaves its dense path, `EFFOPT_LDL_MATCHING=1` orders the sparse path from the values,
//! `EFFOPT_LDL_NEMIN` sets its amalgamation. `--ldl-only` / `--mumps-only` run one solver.

use std::path::Path;
use std::time::Instant;

use effopt::contact::{samples, solve_with_costs, ContactProblem, Parameterization, SolveOptions};
use effopt::io::{load_problem, Problem};
use effopt::nlp::linear_solver::{self, Choice};
use effopt::nlp::OptionValue;

/// One timed solve.
struct Timing {
    status: String,
    iterations: usize,
    wall: f64,
    /// CPU seconds of the process over the solve (user + system, from `/proc/self/stat`).
    cpu: f64,
    /// Inside Ipopt less inside our callbacks: the linear algebra and Ipopt's own work.
    ipopt_only: f64,
    cost: f64,
    kkt_rows: usize,
    /// The LDLᵀ library's counts over the solve (`None` with MUMPS).
    ldl: Option<linear_solver::LdlCounters>,
}

/// CPU seconds (user + system) of this process so far, from `/proc/self/stat` (fields 14 and
/// 15, in clock ticks of 1/100 s on Linux); 0 where the file cannot be read.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return 0.0;
    };
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let Some(rest) = stat.rfind(')').map(|i| &stat[i + 1..]) else {
        return 0.0;
    };
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |k: usize| {
        fields
            .get(k)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Field 3 (state) is fields[0], so utime (14) and stime (15) are fields[11] and [12].
    (ticks(11) + ticks(12)) / 100.0
}

/// The solve of least CPU time of `repeat` solves.
fn time(
    problem: &ContactProblem,
    options: &SolveOptions,
    choice: Choice,
    repeat: usize,
) -> Option<Timing> {
    linear_solver::set_default(choice);
    let mut best: Option<Timing> = None;
    for _ in 0..repeat {
        let before = linear_solver::ldl_counters();
        let started = Instant::now();
        let cpu_before = cpu_seconds();
        let o = match solve_with_costs(problem, options, Vec::new(), None) {
            Ok(o) => o,
            Err(e) => {
                println!("| error: {e} |");
                return None;
            }
        };
        let wall = started.elapsed().as_secs_f64();
        let cpu = cpu_seconds() - cpu_before;
        let ldl = match (choice, before, linear_solver::ldl_counters()) {
            (Choice::Ldl, Some(b), Some(a)) => Some(a.since(&b)),
            (Choice::Ldl, None, Some(a)) => Some(a),
            _ => None,
        };
        let s = &o.solution;
        if best.as_ref().is_none_or(|b| cpu < b.cpu) {
            best = Some(Timing {
                status: s.status.to_string(),
                iterations: s.iterations,
                wall,
                cpu,
                ipopt_only: o.ipopt_seconds - o.callback_seconds,
                cost: s.objective,
                kkt_rows: linear_solver::kkt_rows(o.variables, o.constraints),
                ldl,
            });
        }
    }
    best
}

fn row(
    name: &str,
    problem: &ContactProblem,
    options: &SolveOptions,
    repeat: usize,
    choices: &[Choice],
) {
    let mut per_iter = Vec::new();
    for &choice in choices {
        let Some(t) = time(problem, options, choice, repeat) else {
            return;
        };
        let its = t.iterations.max(1) as f64;
        per_iter.push((t.wall / its, t.ipopt_only / its, t.cpu / its));
        let counts = t.ldl.map_or_else(
            || " | | | |".to_owned(),
            |c| {
                let f = c.factorizations().max(1) as f64;
                format!(
                    " {} ({} sparse) | {:.2e} | {:.1} | {} |",
                    c.factorizations(),
                    c.sparse,
                    c.nanos as f64 * 1e-9 / f,
                    c.delayed as f64 / f,
                    c.max_front,
                )
            },
        );
        println!(
            "| {name} | {} | {} | {} | {} | {} | {:.4} | {:.2e} | {:.2e} | {:.2e} | {:.6} |{counts}",
            problem.num_intervals(),
            t.kkt_rows,
            format!("{choice:?}").to_lowercase(),
            t.status,
            t.iterations,
            t.wall,
            t.wall / its,
            t.cpu / its,
            t.ipopt_only / its,
            t.cost,
        );
    }
    if per_iter.len() < 2 {
        return;
    }
    println!(
        "| {name} | {} | | MUMPS / LDLᵀ | | | | {:.1}x | {:.1}x | {:.1}x | | | | | |",
        problem.num_intervals(),
        per_iter[0].0 / per_iter[1].0,
        per_iter[0].2 / per_iter[1].2,
        per_iter[0].1 / per_iter[1].1,
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let repeat = args
        .iter()
        .position(|a| a == "--repeat")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    println!("| problem | N_t | KKT rows | linear solver | status | iterations | wall s | s / iteration | CPU s / iteration | Ipopt less callbacks, s / iteration | cost | LDLᵀ factorizations | s / factorization | delays / factorization | largest front |");
    println!("|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    let examples = !args.iter().any(|a| a == "--scaling-only");
    // `--ldl-only` / `--mumps-only`: one solver's rows (no ratio), to measure the sizes where
    // the other takes too long.
    let choices: Vec<Choice> = if args.iter().any(|a| a == "--ldl-only") {
        vec![Choice::Ldl]
    } else if args.iter().any(|a| a == "--mumps-only") {
        vec![Choice::Mumps]
    } else {
        vec![Choice::Mumps, Choice::Ldl]
    };
    let fixed_only = args.iter().any(|a| a == "--fixed-only");
    let names: &[&str] = if examples && !fixed_only {
        &["square-slide", "cam", "pickup-1", "jar-1", "screwdriver"]
    } else {
        &[]
    };
    for name in names {
        let path = Path::new("problems").join(format!("{name}.toml"));
        match load_problem(&path) {
            Ok(Problem::Contact(p)) => row(name, &p, &SolveOptions::default(), repeat, &choices),
            Ok(_) => println!("| {name} | not a contact problem |"),
            Err(e) => println!("| {name} | {e} |"),
        }
    }
    // The square slide with each parameterization fixed, so that both solvers factorize the
    // same KKT systems.
    let fixed: &[(&str, Parameterization)] = if examples {
        &[
            ("square slide (full)", Parameterization::Full),
            ("square slide (reduced)", Parameterization::Reduced),
        ]
    } else {
        &[]
    };
    for &(label, par) in fixed {
        let options = SolveOptions {
            parameterization: Some(par),
            ..SolveOptions::default()
        };
        row(
            label,
            &samples::square_slide(20),
            &options,
            repeat,
            &choices,
        );
    }
    let sizes: Vec<usize> = args
        .iter()
        .position(|a| a == "--scaling")
        .and_then(|i| args.get(i + 1))
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![50, 100, 200]);
    // `--max-iter K` stops the scaling solves after K iterations (their status then says so):
    // the per-iteration time is what they measure.
    let max_iter: Option<i32> = args
        .iter()
        .position(|a| a == "--max-iter")
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok());
    for n_t in sizes {
        let options = SolveOptions {
            ipopt: max_iter
                .map(|k| vec![("max_iter".to_owned(), OptionValue::Int(k))])
                .unwrap_or_default(),
            ..SolveOptions::default()
        };
        row(
            "square slide (scaling)",
            &samples::square_slide(n_t),
            &options,
            1,
            &choices,
        );
    }
}
