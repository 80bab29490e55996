//! Contact NLP benchmarks at N_t = 50, 100, 200, 400: a whole cam solve (from the raw guess,
//! so Ipopt does the work), and one full evaluation (`f`, `grad f`, `g`, Jacobian: the work of
//! one Ipopt iteration in our callbacks) of the cam (full parameterization) and the square slide
//! (reduced). Run with `cargo bench --bench contact`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use effopt::contact::nlp::{ContactNlp, NlpSettings};
use effopt::contact::{self, samples, ContactProblem, SolveOptions};
use effopt::nlp::NlpProblem;

const SIZES: [usize; 4] = [50, 100, 200, 400];

fn cam_solve(c: &mut Criterion) {
    let mut group = c.benchmark_group("cam_solve");
    group.sample_size(10);
    let opts = SolveOptions {
        project_initial_guess: false,
        ..SolveOptions::default()
    };
    for n in SIZES {
        let p = samples::cam(n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &p, |b, p| {
            b.iter(|| contact::solve(p, &opts, None).unwrap())
        });
    }
    group.finish();
}

fn evaluation(c: &mut Criterion, name: &str, make: fn(usize) -> ContactProblem) {
    let mut group = c.benchmark_group(name);
    group.sample_size(10);
    for n in SIZES {
        let p = make(n);
        let mut nlp = ContactNlp::new(&p, &NlpSettings::default(), vec![]).unwrap();
        let x0 = nlp.initial_x().to_vec();
        // Two nearby points, alternated so that every iteration re-evaluates (no cache hit).
        let xs = [
            x0.iter()
                .enumerate()
                .map(|(j, v)| v + 1e-3 * ((j % 7) as f64 - 3.0))
                .collect::<Vec<_>>(),
            x0.iter()
                .enumerate()
                .map(|(j, v)| v - 1e-3 * ((j % 5) as f64 - 2.0))
                .collect::<Vec<_>>(),
        ];
        let mut g = vec![0.0; nlp.num_constraints()];
        let mut grad = vec![0.0; nlp.num_variables()];
        let mut jac = vec![0.0; nlp.jacobian_structure().len()];
        let mut t = 0;
        group.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                t += 1;
                let x = &xs[t % 2];
                let f = nlp.objective(x).unwrap();
                nlp.gradient(x, &mut grad).unwrap();
                nlp.constraints(x, &mut g).unwrap();
                nlp.jacobian_values(x, &mut jac).unwrap();
                f
            })
        });
    }
    group.finish();
}

fn evaluations(c: &mut Criterion) {
    evaluation(c, "cam_evaluation", samples::cam);
    evaluation(c, "square_slide_evaluation", samples::square_slide);
}

criterion_group!(benches, cam_solve, evaluations);
criterion_main!(benches);
