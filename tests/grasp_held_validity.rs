//! The held problem's validity rows (`GraspSettings::held_validity`): one row per friction-cone
//! row of every grasp QP, `>= 0` exactly where the held system is the QP's own solution.
//! Checked on the torque-robust example at a run's design and near it: at the design, with
//! the QPs' own active sets held, every validity row holds and the held metric is the QP's;
//! the rows' Jacobian agrees with finite differences; with a cone row's activity flipped the
//! rows say where the held system stops being the QP.

use effopt::grasp::config::ObjectGrasp;
use effopt::grasp::multistart::{self, MultistartSettings};
use effopt::grasp::nlp::points::VariableLayout;
use effopt::grasp::nlp::{GraspNlp, GraspSettings};
use effopt::grasp::problem::GraspProblem;
use effopt::io::{load_problem, Problem};
use effopt::nlp::check::{check_jacobian, CheckOptions};
use effopt::nlp::NlpProblem;

fn example(name: &str) -> GraspProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap() {
        Problem::Grasp(p) => p,
        other => panic!("{name} is not a grasp problem: {other:?}"),
    }
}

/// The variable vector of run `run`'s reported design.
fn design(p: &GraspProblem, run: usize) -> Vec<f64> {
    let out = multistart::run(p, run, &MultistartSettings::default());
    assert!(out.status.is_usable(), "{out:?}");
    let layout = VariableLayout::new(p);
    let grasps: Vec<ObjectGrasp> = out
        .grasps
        .iter()
        .map(|g| ObjectGrasp {
            effector: g.effector,
            opening: g.opening,
            t: g.t.clone(),
        })
        .collect();
    let mut x = vec![0.0; layout.len()];
    layout.write(&grasps, &mut x);
    x
}

#[test]
fn validity_rows_hold_at_the_design_and_have_exact_derivatives() {
    let p = example("grasp-torque");
    let x0 = design(&p, 0);
    let settings = GraspSettings::default();
    let mut nlp = GraspNlp::new(&p, &settings, x0.clone()).unwrap();
    let base = nlp.num_constraints();
    let own = nlp.active_sets(&x0).unwrap();
    let cone_rows: usize = own.iter().flatten().map(Vec::len).sum();
    let plain_cost = nlp.objective(&x0).unwrap();
    nlp.set_held_validity(true);
    // No rows before an active set is held.
    assert_eq!(nlp.num_constraints(), base);
    nlp.hold_active_sets(Some(own.clone()), &x0);
    assert_eq!(nlp.num_constraints(), base + cone_rows);
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(&x0, &mut g).unwrap();
    // The QPs' own active sets: every condition holds (to the QPs' tolerance) and the held
    // metric is J_G*.
    assert!(g[base..].iter().all(|&v| v > -1e-6), "{:?}", &g[base..]);
    let held_cost = nlp.objective(&x0).unwrap();
    assert!(
        (held_cost - plain_cost).abs() <= 1e-6 * plain_cost.abs().max(1.0),
        "{held_cost} vs {plain_cost}"
    );
    // A flipped cone row: some condition fails at the design (the held system with that row
    // changed is not the QP's solution there).
    let mut flipped = own.clone();
    flipped[0][0][0] = !flipped[0][0][0];
    nlp.hold_active_sets(Some(flipped.clone()), &x0);
    nlp.constraints(&x0, &mut g).unwrap();
    let least = g[base..].iter().copied().fold(f64::INFINITY, f64::min);
    assert!(least < 0.0, "{:?}", &g[base..]);

    // The Jacobian against finite differences, at the design and near it, both active sets.
    let layout = VariableLayout::new(&p);
    for (s, held) in [(0, &own), (1, &own), (2, &flipped), (3, &own)] {
        let mut x: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(j, v)| v + 1e-3 * f64::from(s) * ((j as f64 * 1.7).sin()))
            .collect();
        for k in 0..layout.objects() {
            for i in 0..layout.contacts(k) {
                let v = &mut x[layout.t(k, i)];
                *v = v.clamp(1e-3, 1.0 - 1e-3);
            }
        }
        let mut a = GraspNlp::new(&p, &settings, x.clone()).unwrap();
        let mut c = GraspNlp::new(&p, &settings, x.clone()).unwrap();
        for n in [&mut a, &mut c] {
            n.set_held_validity(true);
            n.hold_active_sets(Some(held.clone()), &x);
        }
        let structure = c.jacobian_structure();
        let rep = check_jacobian(
            &x,
            c.num_constraints(),
            |x, g: &mut [f64]| a.constraints(x, g).unwrap(),
            &structure,
            |x, v: &mut [f64]| c.jacobian_values(x, v).unwrap(),
            &CheckOptions::default(),
        );
        assert!(rep.passed(), "constraints at step {s}: {rep}");
    }
}
