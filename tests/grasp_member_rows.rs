//! The per-object non-penetration rows (`GraspSettings::member_rows`, one row per contact and
//! other object) against the union rows (one per contact, the signed distance to the union of
//! the other objects' sweeps): the same feasible set, and exact derivatives. Checked on the
//! torque-robust example at a run's design (contacts next to other objects' sweeps) and at
//! perturbations of it.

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
    let mut settings = MultistartSettings::default();
    settings.nlp.member_rows = true;
    let out = multistart::run(p, run, &settings);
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

fn rows(p: &GraspProblem, member_rows: bool, x: &[f64]) -> Vec<f64> {
    let settings = GraspSettings {
        member_rows,
        ..GraspSettings::default()
    };
    let mut nlp = GraspNlp::new(p, &settings, x.to_vec()).unwrap();
    let mut g = vec![0.0; nlp.num_constraints()];
    nlp.constraints(x, &mut g).unwrap();
    g
}

#[test]
fn member_rows_say_what_the_union_rows_say() {
    let p = example("grasp-torque");
    let k = p.objects.len();
    let m: usize = p.objects.iter().map(|o| o.object.contacts.len()).sum();
    let x0 = design(&p, 0);
    let mut near = 0;
    let mut inside = 0;
    for s in 0..12 {
        // The design, then perturbations that push contacts into and out of other sweeps.
        let x: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(j, v)| v + 0.02 * f64::from(s) * ((j as f64 * 1.3 + f64::from(s)).sin()))
            .collect();
        let union = rows(&p, false, &x);
        let split = rows(&p, true, &x);
        assert_eq!(union.len(), 3 * m);
        assert_eq!(split.len(), (k - 1) * m + 2 * m);
        for c in 0..m {
            let least = split[(k - 1) * c..(k - 1) * (c + 1)]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            let u = union[c];
            // Outside the union = outside every member; there the distance to the union is the
            // least distance to a member.
            assert_eq!(
                u >= 0.0,
                least >= 0.0,
                "contact {c} at step {s}: {u} vs {least}"
            );
            if u >= 0.0 {
                assert!(
                    (u - least).abs() <= 1e-9 * (1.0 + u.abs()),
                    "{u} vs {least}"
                );
            } else {
                inside += 1;
            }
            near += usize::from(u.abs() < 0.05);
        }
        // The visibility and occlusion rows are the same rows.
        assert_eq!(&union[m..], &split[(k - 1) * m..]);
    }
    assert!(
        near > 10 && inside > 0,
        "the points test contacts near sweeps: {near}, {inside}"
    );
}

#[test]
fn member_rows_have_exact_derivatives_near_a_design() {
    let p = example("grasp-torque");
    let x0 = design(&p, 0);
    let layout = VariableLayout::new(&p);
    let settings = GraspSettings {
        member_rows: true,
        ..GraspSettings::default()
    };
    for s in 1..4 {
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
