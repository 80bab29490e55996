//! Every constraint and cost derivative of the contact NLP against central differences, for
//! both parameterizations, on several small problems built in code, at perturbed points (away
//! from the symmetric initial guesses, where signed distances sit on ridges).

use effopt::contact::costs::{CostContext, CostFunction, StateGradient};
use effopt::contact::layout::{FreeVariable, Layout};
use effopt::contact::nlp::{ContactNlp, NlpSettings};
use effopt::contact::{samples, ContactProblem, CostKind, CostTerm, Parameterization};
use effopt::nlp::check::{check_problem, CheckOptions};
use effopt::nlp::NlpProblem;
use nalgebra::Vector2;

/// A deterministic perturbation in [-amp, amp].
fn perturb(x: &[f64], amp: f64, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    x.iter()
        .map(|v| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            v + amp * (2.0 * u - 1.0)
        })
        .collect()
}

/// Keeps the effector near theta = 0 and reads phi: a user term exercising the public API.
struct UserTerm;
impl CostFunction for UserTerm {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        let mut v: f64 = ctx
            .poses()
            .iter()
            .map(|p| p.theta * p.theta + 0.1 * p.x * p.y)
            .sum();
        v += 0.3 * ctx.phi(0, 1);
        v
    }
    fn gradient(&self, ctx: &CostContext<'_>, grad: &mut StateGradient<'_>) {
        for (k, p) in ctx.poses().iter().enumerate() {
            grad.add_pose(k, [0.1 * p.y, 0.1 * p.x, 2.0 * p.theta]);
        }
        ctx.add_phi_gradient(0, 1, 0.3, grad);
    }
}

fn check(problem: &ContactProblem, param: Parameterization, amp: f64, seeds: &[u64]) {
    let settings = NlpSettings {
        parameterization: param,
        ..NlpSettings::default()
    };
    let user = UserTerm;
    let mut nlp = ContactNlp::new(problem, &settings, vec![(0.7, &user as &dyn CostFunction)])
        .expect("the NLP builds");
    assert_eq!(
        nlp.layout().is_full(),
        param == Parameterization::Full,
        "parameterization"
    );
    let x0 = nlp.initial_x().to_vec();
    for &seed in seeds {
        let x = perturb(&x0, amp, seed);
        let mut g = vec![0.0; nlp.num_constraints()];
        nlp.constraints(&x, &mut g)
            .expect("evaluates at the perturbed point");
        let rep = check_problem(&mut nlp, &x, &CheckOptions::default());
        assert!(
            rep.passed(),
            "{:?} {param:?} seed {seed}:\n{rep}",
            problem.name
        );
    }
}

fn with_all_costs(mut p: ContactProblem) -> ContactProblem {
    p.cost = vec![
        CostTerm {
            weight: 0.5,
            kind: CostKind::Proximity,
        },
        CostTerm {
            weight: 2.0,
            kind: CostKind::Motion {
                direction: Vector2::new(0.6, 0.8),
            },
        },
        CostTerm {
            weight: 1.5,
            kind: CostKind::PathLength { contacts: None },
        },
        CostTerm {
            weight: 0.2,
            kind: CostKind::PathLength {
                contacts: Some(vec![0]),
            },
        },
        CostTerm {
            weight: 1.0,
            kind: CostKind::Constant,
        },
    ];
    p
}

#[test]
fn cam_full() {
    check(
        &with_all_costs(samples::cam(6)),
        Parameterization::Full,
        0.05,
        &[1, 2, 3],
    );
}

#[test]
fn cam_free_start_reduced() {
    // N_d = N_c with a free start: the only variable is theta_E[0]; all else follows.
    let mut p = with_all_costs(samples::cam(6));
    p.effector.fix_start = false;
    check(&p, Parameterization::Reduced, 0.05, &[1, 2]);
}

#[test]
fn square_slide_both() {
    let p = with_all_costs(samples::square_slide(6));
    check(&p, Parameterization::Full, 0.05, &[4, 5, 6]);
    check(&p, Parameterization::Reduced, 0.05, &[4, 5, 6]);
}

#[test]
fn scoop_slide_full() {
    let p = with_all_costs(samples::scoop_slide(8));
    check(&p, Parameterization::Full, 0.03, &[7, 8]);
}

/// In the degenerate (parallel-tangent) phase the reduced parameterization keeps the object's
/// orientation fixed in the effector frame, so the top faces of those snapshots stay on one line
/// through the contact points: their signed distances are identically 0, on the union's
/// boundary, where the SDF has no derivative (a tie between snapshots). Those rows are left out;
/// every other row, and the cost without `J_d`, is checked — which exercises the Newton solve
/// with `s_0` free and its implicit-function derivatives.
#[test]
fn scoop_slide_reduced_smooth_rows() {
    let mut p = with_all_costs(samples::scoop_slide(8));
    p.cost.retain(|t| t.kind != CostKind::Proximity);
    let settings = NlpSettings {
        parameterization: Parameterization::Reduced,
        ..NlpSettings::default()
    };
    let mut nlp = ContactNlp::new(&p, &settings, vec![]).unwrap();
    assert!(!nlp.layout().is_full());
    let x0 = nlp.initial_x().to_vec();
    // (Seed 8 lands within 1e-6 of an SDF ridge of a corner contact: a true kink, left out.)
    for seed in [7, 9, 10] {
        let x = perturb(&x0, 0.03, seed);
        let m = nlp.num_constraints();
        let mut g = vec![0.0; m];
        nlp.constraints(&x, &mut g).unwrap();
        let keep: Vec<usize> = (0..m).filter(|&r| g[r].abs() > 1e-6).collect();
        assert!(
            keep.len() > m / 2,
            "most rows are smooth: {} of {m}",
            keep.len()
        );
        let full = nlp.jacobian_structure();
        let mut row_of = vec![usize::MAX; m];
        for (q, &r) in keep.iter().enumerate() {
            row_of[r] = q;
        }
        let picked: Vec<usize> = (0..full.len())
            .filter(|&e| row_of[full[e].0] != usize::MAX)
            .collect();
        let structure: Vec<(usize, usize)> = picked
            .iter()
            .map(|&e| (row_of[full[e].0], full[e].1))
            .collect();
        let cell = std::cell::RefCell::new(&mut nlp);
        let mut gbuf = vec![0.0; m];
        let mut vbuf = vec![0.0; full.len()];
        let rep = effopt::nlp::check::check_jacobian(
            &x,
            keep.len(),
            |x, out| {
                cell.borrow_mut().constraints(x, &mut gbuf).unwrap();
                for (q, &r) in keep.iter().enumerate() {
                    out[q] = gbuf[r];
                }
            },
            &structure,
            |x, vals| {
                cell.borrow_mut().jacobian_values(x, &mut vbuf).unwrap();
                for (t, &e) in picked.iter().enumerate() {
                    vals[t] = vbuf[e];
                }
            },
            &CheckOptions::default(),
        );
        assert!(rep.passed(), "seed {seed}: {rep}");
        let rep = effopt::nlp::check::check_gradient(
            &x,
            |x| cell.borrow_mut().objective(x).unwrap(),
            |x, out| cell.borrow_mut().gradient(x, out).unwrap(),
            &CheckOptions::default(),
        );
        assert!(rep.passed(), "seed {seed}: {rep}");
    }
}

#[test]
fn pickup_both_with_obstacles_and_rates() {
    let mut p = with_all_costs(samples::pickup(6));
    check(&p, Parameterization::Full, 0.05, &[9, 10]);
    check(&p, Parameterization::Reduced, 0.05, &[9, 10]);
    p.effector.fix_start = false;
    check(&p, Parameterization::Full, 0.05, &[11]);
    check(&p, Parameterization::Reduced, 0.05, &[11]);
}

#[test]
fn reduced_switches_free_variable_where_tangents_are_parallel() {
    let n_t = 8;
    let p = samples::scoop_slide(n_t);
    let settings = NlpSettings {
        parameterization: Parameterization::Reduced,
        ..NlpSettings::default()
    };
    let nlp = ContactNlp::new(&p, &settings, vec![]).unwrap();
    let Layout::Reduced(l) = nlp.layout() else {
        panic!("the reduced layout was requested")
    };
    // Up to step n_t / 2 the corner tangent turns (it is parallel to contact 0's from n_t / 2
    // on): theta is free.
    for k in 1..=n_t / 2 {
        assert_eq!(l.free_variables(k), vec![FreeVariable::Pose(2)], "step {k}");
    }
    // Afterwards both tangents are parallel at k - 1 and k: theta is determined, s_0 is free.
    for k in n_t / 2 + 1..=n_t {
        assert_eq!(
            l.free_variables(k),
            vec![FreeVariable::PathLength(0)],
            "step {k}"
        );
    }
}
