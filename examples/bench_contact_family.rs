//! Solves the whole generated contact family (`tests/contact_gen`: seeded problems with known
//! feasible answers) and prints one row per family: cases, the share `solved` and verified,
//! median iterations, CPU and wall seconds (of all cases, then of the solved ones), the worst
//! violation of a reported point, how the others ended; then the same by cost term, and the
//! checks of the known answers themselves.
//!
//! `bench_contact_family [CASES_PER_FAMILY] [CPU_LIMIT_SECONDS] [DIR]` (defaults 25 and 5: an
//! observer stops a solve at the first iteration past that much CPU time, status
//! `interrupted`). With `DIR`, every case that does not end solved and verified is written
//! there as a problem file `NAME.json` (for `effopt solve`) with its known motion in
//! `NAME.known.json`. Run by `scripts/bench` in release mode; one solve at a time.

#[path = "../tests/contact_gen/mod.rs"]
mod contact_gen;

use std::collections::BTreeMap;

use contact_gen::{check_known, exact, generate, run, Case, Family, Run, COSTS};

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn row(label: &str, runs: &[&Run]) {
    let solved = runs.iter().filter(|r| r.ok()).count();
    let mut endings: BTreeMap<String, usize> = BTreeMap::new();
    for r in runs.iter().filter(|r| !r.ok()) {
        let key = if r.status == effopt::nlp::Status::Solved {
            "solved but not verified".to_string()
        } else {
            r.status.to_string()
        };
        *endings.entry(key).or_default() += 1;
    }
    let others: Vec<String> = endings.iter().map(|(k, n)| format!("{k} {n}")).collect();
    let worst = runs.iter().map(|r| r.max_violation).fold(0.0f64, |a, b| {
        if b.is_nan() {
            f64::NAN
        } else {
            a.max(b)
        }
    });
    if runs.is_empty() {
        return;
    }
    let ok: Vec<&&Run> = runs.iter().filter(|r| r.ok()).collect();
    let or_dash = |v: f64, digits: usize| {
        if v.is_nan() {
            "-".to_string()
        } else {
            format!("{v:.digits$}")
        }
    };
    println!(
        "| {label} | {} | {:.0}% | {} | {} | {} | {} | {} | {:.1e} | {} |",
        runs.len(),
        100.0 * solved as f64 / runs.len() as f64,
        median(runs.iter().map(|r| r.iterations as f64).collect()),
        or_dash(median(runs.iter().map(|r| r.cpu_seconds).collect()), 3),
        or_dash(median(runs.iter().map(|r| r.seconds).collect()), 3),
        or_dash(median(ok.iter().map(|r| r.iterations as f64).collect()), 0),
        or_dash(median(ok.iter().map(|r| r.cpu_seconds).collect()), 3),
        worst,
        if others.is_empty() {
            "-".to_string()
        } else {
            others.join(", ")
        }
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count: u64 = args.first().and_then(|a| a.parse().ok()).unwrap_or(25);
    let limit: f64 = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(5.0);
    let dump = args.get(2).map(std::path::PathBuf::from);
    if let Some(dir) = &dump {
        std::fs::create_dir_all(dir).expect("the output directory can be created");
    }
    let mut results: Vec<(Case, Run)> = Vec::new();
    let (mut brute_bad, mut verify_bad, mut verify_worst) = (0, 0, 0.0f64);
    for family in Family::ALL {
        for seed in 0..count {
            let case = generate(family, seed);
            let tol = case.problem.solver.tolerance;
            if exact::check(&case.problem, &case.known).max() > tol {
                brute_bad += 1;
            }
            let v = check_known(&case);
            if !v.passed_within(tol) {
                verify_bad += 1;
                verify_worst = verify_worst.max(v.max_violation());
            }
            let r = run(&case, Some(limit));
            eprintln!(
                "{case}: {} {} it {:.3} s CPU {:.3} s wall, violation {:.1e}",
                r.status, r.iterations, r.cpu_seconds, r.seconds, r.max_violation
            );
            if let (Some(dir), false) = (&dump, r.ok()) {
                let name = case.problem.name.clone().unwrap_or_default();
                let write = |file: String, text: String| {
                    std::fs::write(dir.join(file), text).expect("the case file can be written")
                };
                write(
                    format!("{name}.json"),
                    contact_gen::file::problem_json(&case.problem),
                );
                write(
                    format!("{name}.known.json"),
                    contact_gen::file::known_json(&case),
                );
            }
            results.push((case, r));
        }
    }
    println!(
        "## generated contact family: {count} cases per family, {limit} s CPU limit per solve"
    );
    println!("| family | cases | solved and verified | median iterations | median CPU s | median wall s | solved: median iterations | solved: median CPU s | worst violation | other endings |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for family in Family::ALL {
        let runs: Vec<&Run> = results
            .iter()
            .filter(|(c, _)| c.family == family)
            .map(|(_, r)| r)
            .collect();
        row(family.name(), &runs);
    }
    let all: Vec<&Run> = results.iter().map(|(_, r)| r).collect();
    row("all", &all);
    println!();
    println!("| cost term | cases | solved and verified | median iterations | median CPU s | median wall s | solved: median iterations | solved: median CPU s | worst violation | other endings |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    for cost in COSTS {
        let runs: Vec<&Run> = results
            .iter()
            .filter(|(c, _)| c.cost == cost)
            .map(|(_, r)| r)
            .collect();
        row(cost, &runs);
    }
    println!();
    println!(
        "known answers: {} of {} fail the brute-force check; {} of {} fail contact::verify (worst {:.1e})",
        brute_bad,
        results.len(),
        verify_bad,
        results.len(),
        verify_worst
    );
}
