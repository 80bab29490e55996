//! The gripper design NLP, Problem (3.4): derivative checks of every constraint and cost (plain
//! and torque-robust), a small two-object problem that solves, determinism of runs, and shard
//! selection equal to single selection, and the cost's object order after a failed QP.

use effopt::geometry::{Polygon, Pose};
use effopt::grasp::cost::{CompactCost, CostContext, PlacementCost};
use effopt::grasp::multistart::{
    self, make_start, select, MultistartSettings, RunOutcome, ShardOutcomes, ShardSpec,
};
use effopt::grasp::nlp::keepout::KeepoutSettings;
use effopt::grasp::nlp::points::VariableLayout;
use effopt::grasp::nlp::{GraspNlp, GraspSettings};
use effopt::grasp::problem::{
    DesignObject, EdgeContact, GraspObject, GraspProblem, GripperCost, Jaw,
};
use effopt::grasp::scale::Scale;
use effopt::io::{load_problem, Problem};
use effopt::nlp::check::{check_gradient, check_jacobian, CheckOptions};
use effopt::nlp::NlpProblem;
use nalgebra::Point2;

fn example(name: &str) -> GraspProblem {
    let path = format!("{}/problems/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match load_problem(&path).unwrap() {
        Problem::Grasp(p) => p,
        other => panic!("{name} is not a grasp problem: {other:?}"),
    }
}

fn object(vertices: &[[f64; 2]], pose: Pose, contacts: &[(usize, f64, Jaw)]) -> DesignObject {
    let v: Vec<Point2<f64>> = vertices.iter().map(|p| Point2::new(p[0], p[1])).collect();
    DesignObject {
        object: GraspObject {
            polygon: Polygon::new(v.clone()).unwrap(),
            vertices_as_written: v,
            contacts: contacts
                .iter()
                .map(|&(edge, t, jaw)| EdgeContact { edge, t, jaw })
                .collect(),
        },
        pose,
        t_given: vec![true; contacts.len()],
        auto: None,
    }
}

/// A square and a perturbed triangle-ish quadrilateral, two contacts per jaw on the square.
fn two_objects(torque_robust: bool) -> GraspProblem {
    let square = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let quad = [[-0.8, -0.7], [0.9, -0.6], [0.7, 0.8], [-0.9, 0.6]];
    GraspProblem {
        name: None,
        friction: 0.3,
        preload: 1.0,
        torque_robust,
        wrench: [0.0; 3],
        cost: GripperCost::Compact,
        cost_weight: 1.0,
        restarts: 4,
        keep: 2,
        seed: 7,
        margin: 0.0,
        objects: vec![
            object(
                &square,
                Pose::new(0.0, 0.0, 0.0),
                &[
                    (3, 0.3, Jaw::Zero),
                    (3, 0.7, Jaw::Zero),
                    (1, 0.3, Jaw::One),
                    (1, 0.7, Jaw::One),
                ],
            ),
            object(
                &quad,
                Pose::new(4.0, 1.0, 0.3),
                &[(3, 0.5, Jaw::Zero), (1, 0.5, Jaw::One)],
            ),
        ],
    }
}

fn start_of(problem: &GraspProblem, run: usize) -> Vec<f64> {
    let s = make_start(problem, run, &MultistartSettings::default());
    assert!(s.report.feasible, "{:?}", s.report);
    let layout = VariableLayout::new(problem);
    let mut x = vec![0.0; layout.len()];
    layout.write(&s.grasps, &mut x);
    x
}

/// Checks the objective gradient and the constraint Jacobian at `x`.
fn check_all(problem: &GraspProblem, x: &[f64]) {
    let settings = GraspSettings::default();
    let mut a = GraspNlp::new(problem, &settings, x.to_vec()).unwrap();
    let mut b = GraspNlp::new(problem, &settings, x.to_vec()).unwrap();
    let opts = CheckOptions::default();
    let rep = check_gradient(
        x,
        |x| a.objective(x).unwrap(),
        |x, g: &mut [f64]| b.gradient(x, g).unwrap(),
        &opts,
    );
    assert!(rep.passed(), "objective: {rep}");
    let m = b.num_constraints();
    let structure = b.jacobian_structure();
    let mut c = GraspNlp::new(problem, &settings, x.to_vec()).unwrap();
    let rep = check_jacobian(
        x,
        m,
        |x, g: &mut [f64]| a.constraints(x, g).unwrap(),
        &structure,
        |x, v: &mut [f64]| c.jacobian_values(x, v).unwrap(),
        &opts,
    );
    assert!(rep.passed(), "constraints: {rep}");
}

#[test]
fn derivatives_of_the_two_object_problem() {
    for torque in [false, true] {
        let p = two_objects(torque);
        for run in 0..3 {
            check_all(&p, &start_of(&p, run));
        }
    }
}

#[test]

fn derivatives_on_the_examples_at_starts_and_solutions() {
    for name in ["grasp-compact", "grasp-torque", "grasp-nonconvex"] {
        let p = example(name);
        for run in 0..2 {
            check_all(&p, &start_of(&p, run));
        }
        let out = multistart::run(&p, 0, &MultistartSettings::default());
        if out.cost.is_some() {
            let layout = VariableLayout::new(&p);
            let mut x = vec![0.0; layout.len()];
            let grasps: Vec<_> = out
                .grasps
                .iter()
                .map(|g| effopt::grasp::config::ObjectGrasp {
                    effector: g.effector,
                    opening: g.opening,
                    t: g.t.clone(),
                })
                .collect();
            layout.write(&grasps, &mut x);
            // Near the solution, off the SDF's ridges and the union's corners where active
            // constraints sit (there the derivative is one-sided): a small deterministic
            // perturbation, t kept strictly inside [0, 1] for central differences.
            for (j, v) in x.iter_mut().enumerate() {
                *v += 1e-3 * ((j as f64 * 1.7).sin());
            }
            for k in 0..layout.objects() {
                for i in 0..layout.contacts(k) {
                    let v = &mut x[layout.t(k, i)];
                    *v = v.clamp(1e-3, 1.0 - 1e-3);
                }
            }
            if GraspNlp::new(&p, &GraspSettings::default(), x.clone())
                .unwrap()
                .objective(&x)
                .is_ok()
            {
                check_all(&p, &x);
            }
        }
    }
}

/// A user J_P term: the squared opening of every object (a smaller gripper stroke).
struct Stroke;
impl PlacementCost for Stroke {
    fn value(&self, ctx: &CostContext<'_>) -> f64 {
        (0..ctx.objects)
            .map(|k| ctx.x[ctx.layout.gamma(k)].powi(2))
            .sum()
    }
    fn add_gradient(&self, ctx: &CostContext<'_>, grad: &mut [f64]) {
        for k in 0..ctx.objects {
            grad[ctx.layout.gamma(k)] += 2.0 * ctx.x[ctx.layout.gamma(k)];
        }
    }
}

#[test]
fn user_cost_terms_enter_the_objective() {
    let p = two_objects(false);
    let x = start_of(&p, 0);
    let s = GraspSettings::default();
    let mut plain = GraspNlp::new(&p, &s, x.clone()).unwrap();
    let terms: Vec<Box<dyn PlacementCost>> = vec![Box::new(CompactCost), Box::new(Stroke)];
    let mut with = GraspNlp::with_cost_terms(&p, &s, x.clone(), terms).unwrap();
    let layout = VariableLayout::new(&p);
    let extra: f64 = (0..2).map(|k| x[layout.gamma(k)].powi(2)).sum();
    let diff = with.objective(&x).unwrap() - plain.objective(&x).unwrap();
    assert!((diff - extra).abs() < 1e-9, "{diff} vs {extra}");
}

#[test]
fn two_object_problem_solves() {
    let p = two_objects(false);
    let settings = MultistartSettings::default();
    let outcomes: Vec<RunOutcome> = (0..p.restarts)
        .map(|r| multistart::run(&p, r, &settings))
        .collect();
    let sol = select(&outcomes, p.keep);
    assert_eq!(sol.runs, p.restarts);
    let best = &sol.solutions[0];
    // A valid gripper: Eq. (3.3) holds exactly (in the file's units: the tolerance times the
    // characteristic length), and no usable word on a point that fails it.
    let scale = Scale::of(&p);
    let tol = 1e-6 * scale.length;
    assert!(best.status.is_usable(), "{outcomes:#?}");
    assert!(best.max_violation <= tol, "{outcomes:#?}");
    for o in &outcomes {
        if o.status.is_usable() {
            assert!(o.max_violation.unwrap() <= tol);
        }
    }
    // The QP is feasible at the solution, and the solution is better than its start (both
    // in the internal units the runs work in).
    assert!(best.grasps.iter().all(|g| g.quality.is_some()));
    let internal = scale.to_internal(&p);
    let x0 = start_of(&internal, best.run);
    let mut nlp = GraspNlp::new(&internal, &settings.nlp, x0.clone()).unwrap();
    assert!(best.cost < nlp.objective(&x0).unwrap());
    // Sorted best first.
    for w in sol.solutions.windows(2) {
        assert!(w[0].cost <= w[1].cost);
    }
}

#[test]
fn runs_are_deterministic_and_shards_merge_to_the_single_result() {
    let p = two_objects(true);
    let settings = MultistartSettings::default();
    let runs = 5;
    let all: Vec<RunOutcome> = (0..runs)
        .map(|r| multistart::run(&p, r, &settings))
        .collect();
    // Same run index, same result (apart from timings).
    let again = multistart::run(&p, 3, &settings);
    assert_eq!(again.grasps, all[3].grasps);
    assert_eq!(again.cost, all[3].cost);
    let single = select(&all, 2);
    let mut shards = Vec::new();
    for index in 0..3 {
        let spec = ShardSpec { index, count: 3 };
        let outs: Vec<RunOutcome> = spec.runs(runs).map(|r| all[r].clone()).collect();
        let shard = ShardOutcomes::from_outcomes(outs, 2);
        // Through JSON, as worker processes ship it.
        let text = serde_json::to_string(&shard).unwrap();
        shards.push(serde_json::from_str(&text).unwrap());
    }
    let merged = multistart::select_merged(&ShardOutcomes::merge(shards, 2));
    assert_eq!(merged.runs, single.runs);
    assert_eq!(merged.solutions, single.solutions);
    let covered: Vec<usize> = (0..3)
        .flat_map(|i| ShardSpec { index: i, count: 3 }.runs(runs))
        .collect();
    let mut sorted = covered.clone();
    sorted.sort();
    assert_eq!(sorted, (0..runs).collect::<Vec<_>>());
}

fn keepout_settings() -> GraspSettings {
    GraspSettings {
        jaw_keepout: Some(KeepoutSettings::default()),
        ..GraspSettings::default()
    }
}

/// Objective gradient and constraint Jacobian with the jaw keep-outs of Sec. 3.5.3 on.
fn check_keepouts(problem: &GraspProblem, x: &[f64]) {
    let settings = keepout_settings();
    let mut a = GraspNlp::new(problem, &settings, x.to_vec()).unwrap();
    let mut b = GraspNlp::new(problem, &settings, x.to_vec()).unwrap();
    let structure = b.jacobian_structure();
    let m = b.num_constraints();
    let rep = check_jacobian(
        x,
        m,
        |x, g: &mut [f64]| a.constraints(x, g).unwrap(),
        &structure,
        |x, v: &mut [f64]| b.jacobian_values(x, v).unwrap(),
        &CheckOptions::default(),
    );
    assert!(rep.passed(), "keep-out constraints: {rep}");
}

#[test]
fn keepout_derivatives() {
    let p = two_objects(false);
    for run in 0..3 {
        let mut x = start_of(&p, run);
        check_keepouts(&p, &x);
        // Pull the objects together so that keep-outs come close to contacts.
        let layout = VariableLayout::new(&p);
        x[layout.gamma(1)] *= 0.5;
        check_keepouts(&p, &x);
    }
    let c = example("grasp-compact");
    check_keepouts(&c, &start_of(&c, 0));
}

/// With keep-outs on, at the best solution no contact of one jaw lies inside the other jaw's
/// material trapezoids while closing on any object: the trapezoids (built here independently
/// of the NLP) mapped into the opposing jaw's frame at every grasp's opening and swept along
/// the closing motion contain no contact point.
#[test]
fn keepouts_keep_contacts_out_of_the_other_jaw() {
    let p = two_objects(false);
    let settings = MultistartSettings {
        nlp: keepout_settings(),
        ..MultistartSettings::default()
    };
    let outcomes: Vec<RunOutcome> = (0..p.restarts)
        .map(|r| multistart::run(&p, r, &settings))
        .collect();
    let sol = select(&outcomes, 1);
    let best = &sol.solutions[0];
    assert!(
        best.max_violation <= 1e-6 * Scale::of(&p).length,
        "{outcomes:#?}"
    );
    let layout = VariableLayout::new(&p);
    let mut x = vec![0.0; layout.len()];
    let grasps: Vec<_> = best
        .grasps
        .iter()
        .map(|g| effopt::grasp::config::ObjectGrasp {
            effector: g.effector,
            opening: g.opening,
            t: g.t.clone(),
        })
        .collect();
    layout.write(&grasps, &mut x);
    let mut nlp = GraspNlp::new(&p, &settings.nlp, x.clone()).unwrap();
    let points = nlp.contact_points(&x).to_vec();
    let ks = KeepoutSettings::default();
    let d = effopt::grasp::nlp::max_diameter(&p);
    let length = settings.nlp.sweep_factor * d;
    for (k, g) in grasps.iter().enumerate() {
        for src in &points {
            // Jaw j' material behind its contact (against its closing direction s_j').
            let s_src = if src.jaw == 0 { 1.0 } else { -1.0 };
            let back = -s_src * ks.depth * d;
            let trap = [
                Point2::new(src.p.x, src.p.y - ks.front_half_width * d),
                Point2::new(src.p.x + back, src.p.y - ks.back_half_width * d),
                Point2::new(src.p.x + back, src.p.y + ks.back_half_width * d),
                Point2::new(src.p.x, src.p.y + ks.front_half_width * d),
            ];
            // Into the other jaw's frame at grasp k: + s_j gamma[k] e_x, s_j = -s_j'.
            let shift = nalgebra::Vector2::new(-s_src * g.opening, 0.0);
            let moved = Polygon::new(trap.iter().map(|q| q + shift).collect()).unwrap();
            let swept = effopt::geometry::sweep::sweep(
                &moved,
                &nalgebra::Vector2::new(-s_src, 0.0),
                length,
            )
            .unwrap();
            let region = effopt::geometry::boolean::union(&[swept.vertices().to_vec()]);
            for c in points.iter().filter(|c| c.jaw != src.jaw) {
                assert!(
                    !effopt::geometry::boolean::regions_contain(&region, &c.p),
                    "contact {}/{} inside the other jaw's keep-out at grasp {k}",
                    c.object,
                    c.contact
                );
            }
        }
    }
}

/// A cost evaluation that fails at an object's QP solves that object first next time (no other
/// object's QP is solved for a trial point that fails again), and the order changes no number.
#[test]
fn a_failing_object_is_solved_first_and_the_cost_is_unchanged() {
    let p = Scale::of(&two_objects(false)).to_internal(&two_objects(false));
    let x0 = start_of(&p, 0);
    let settings = GraspSettings::default();
    let layout = VariableLayout::new(&p);
    // A point where object 1's grasp QP fails and object 0's does not: object 1 turned.
    let mut probe = GraspNlp::new(&p, &settings, x0.clone()).unwrap();
    let mut x_fail = (1..72)
        .map(|i| {
            let mut x = x0.clone();
            x[layout.theta(1)] += f64::from(i) * std::f64::consts::PI / 36.0;
            x
        })
        .find(|x| {
            let q = probe.object_metrics(x);
            q[0].is_some() && q[1].is_none()
        })
        .expect("some orientation of object 1 makes its QP infeasible");
    // Object 0 off its start too, so that its QP is solved anew (not its start's solution).
    x_fail[layout.t(0, 0)] += 2e-3;
    let q = probe.object_metrics(&x_fail);
    assert!(q[0].is_some() && q[1].is_none());
    let mut nlp = GraspNlp::new(&p, &settings, x0.clone()).unwrap();
    let solves = |nlp: &GraspNlp<'_>| nlp.stats().qp_solves;
    let before = solves(&nlp);
    assert!(nlp.objective(&x_fail).is_err());
    // Object 0 first (its QP solves), then object 1's fails.
    assert_eq!(solves(&nlp) - before, 2);
    // Object 0 moved a little, object 1 as before: only object 1's QP is solved (it fails).
    let mut x_fail2 = x_fail.clone();
    x_fail2[layout.t(0, 0)] += 1e-3;
    assert!(probe.object_metrics(&x_fail2)[0].is_some());
    let before = solves(&nlp);
    assert!(nlp.objective(&x_fail2).is_err());
    assert_eq!(solves(&nlp) - before, 1);
    assert_eq!(nlp.stats().failed_cost_evaluations, 2);
    // Back at the start, with object 1 now solved first: the same bits as a fresh NLP's.
    let mut fresh = GraspNlp::new(&p, &settings, x0.clone()).unwrap();
    let mut x1 = x0.clone();
    x1[layout.t(0, 1)] += 1e-3;
    for x in [&x0, &x1] {
        let (mut g, mut h) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        let (a, b) = (nlp.objective(x).unwrap(), fresh.objective(x).unwrap());
        assert_eq!(a.to_bits(), b.to_bits());
        nlp.gradient(x, &mut g).unwrap();
        fresh.gradient(x, &mut h).unwrap();
        assert!(g.iter().zip(&h).all(|(u, v)| u.to_bits() == v.to_bits()));
    }
}
