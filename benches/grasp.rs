//! The gripper design NLP (Problem (3.4)) on the thesis examples: one cost + constraint
//! evaluation (grasp QPs, swept outlines, signed distances, derivatives) and one full NLP run
//! (start construction + Ipopt) per example. Small sample counts: a run takes about a second.
//!
//! Run: `cargo bench --bench grasp`.

use criterion::{criterion_group, criterion_main, Criterion};
use effopt::grasp::multistart::{self, make_start, MultistartSettings};
use effopt::grasp::nlp::points::VariableLayout;
use effopt::grasp::nlp::GraspNlp;
use effopt::grasp::problem::GraspProblem;
use effopt::io::{load_problem, Problem};
use effopt::nlp::NlpProblem;
use std::hint::black_box;
use std::time::Duration;

fn example(name: &str) -> GraspProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap() {
        Problem::Grasp(p) => p,
        _ => panic!("{name} is not a grasp problem"),
    }
}

fn bench(c: &mut Criterion) {
    let settings = MultistartSettings::default();
    for name in ["grasp-compact", "grasp-torque", "grasp-nonconvex"] {
        let p = example(name);
        let start = make_start(&p, 0, &settings);
        let layout = VariableLayout::new(&p);
        let mut x = vec![0.0; layout.len()];
        layout.write(&start.grasps, &mut x);
        let mut nlp = GraspNlp::new(&p, &settings.nlp, x.clone()).unwrap();
        let m = nlp.num_constraints();
        let nnz = nlp.jacobian_structure().len();
        let (mut g, mut grad, mut jac) = (vec![0.0; m], vec![0.0; x.len()], vec![0.0; nnz]);
        c.bench_function(&format!("{name}/evaluation"), |b| {
            b.iter(|| {
                // A fresh point each time (the NLP and the QPs cache per x): move theta_E[0].
                x[2] += 1e-9;
                nlp.gradient(&x, &mut grad).unwrap();
                nlp.constraints(&x, &mut g).unwrap();
                nlp.jacobian_values(&x, &mut jac).unwrap();
                black_box(&jac);
            })
        });
        let mut group = c.benchmark_group(format!("{name}/run"));
        group.sample_size(10);
        group.measurement_time(Duration::from_secs(20));
        let mut r = 0;
        group.bench_function("nlp_run", |b| {
            b.iter(|| {
                r += 1;
                black_box(multistart::run(&p, r, &settings))
            })
        });
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
