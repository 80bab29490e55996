//! One run of the multi-start: Ipopt on Problem (3.4) from the run's start, watched by
//! [`crate::nlp::stall`], in the problem's internal units ([`crate::grasp::scale`]); the
//! reported point (Ipopt's last iterate or the cheapest feasible point evaluated on the way,
//! measured exactly), its termination, residuals and status ([`crate::nlp::classify`]), and
//! the design's jaws (Sec. 3.1.2).

use std::time::Instant;

use super::polish::{HeldReport, HeldVerdict};
use super::start::{make_start_from, StartHint};
use super::{MultistartSettings, RunOutcome, StartReport};
use crate::grasp::auto;
use crate::grasp::config::ObjectGrasp;
use crate::grasp::cost::{file_cost_terms, PlacementCost};
use crate::grasp::jaws::{build_jaws, JawSettings};
use crate::grasp::nlp::{max_diameter, GraspNlp, GraspSettings};
use crate::grasp::problem::GraspProblem;
use crate::grasp::scale::Scale;
use crate::grasp::solution::GraspRecord;
use crate::grasp::verify::{verify_grasp_with, GraspVerification, VerifySettings};
use crate::nlp::residuals::Multipliers;
use crate::nlp::stall::{Stall, StallDetector, StallSettings};
use crate::nlp::{
    classify, IpoptStatus, Residuals, Solver, SolverOptions, Status, StopRule, Termination,
};

/// How much cheaper (relative) than a converged last iterate a trial point evaluated on the
/// way must be to be reported instead ([`run_with_terms`]).
const CONVERGED_MARGIN: f64 = 1e-4;

/// The Ipopt options of a run.
pub fn solver_options(settings: &GraspSettings) -> SolverOptions {
    SolverOptions::default()
        .max_iterations(settings.max_iterations)
        .tolerance(settings.tolerance)
        .number("constr_viol_tol", settings.constraint_tolerance)
        .string("mu_strategy", "adaptive")
        // The metric and the swept signed distances are not smooth everywhere (Secs. 3.3-3.4):
        // end at a feasible point where the cost has stopped changing. With one
        // non-penetration row per contact and other object (`GraspSettings::member_rows`)
        // that exit is off (`acceptable_iter 0`): runs that converge then reach `tol`
        // (`Solve_Succeeded`; measured on the torque-robust auto example, 2026-12-17, 10
        // iterations of an unchanged cost had stopped run 11 as `feasible` 11 iterations
        // before), and the stall detector's plateau rule still ends the runs caught at kinks.
        .stall_acceptance(
            settings.constraint_tolerance,
            1e-6,
            1e-6,
            if settings.member_rows { 0 } else { 10 },
        )
        // The limited-memory Hessian folded into one extended augmented system instead of
        // Sherman-Morrison: one MUMPS solve per direction instead of one per stored pair, and
        // MUMPS 5.5 pays a large fixed cost per call on these small systems (measured: 1.7x
        // faster runs on the compact example, same costs).
        .string("limited_memory_aug_solver", "extended")
}

/// Runs NLP run `run` of `problem`: builds its start, solves Problem (3.4), and reports.
/// No printing, no processes; deterministic in `(problem.seed, run)`.
pub fn run(problem: &GraspProblem, run: usize, settings: &MultistartSettings) -> RunOutcome {
    run_with_terms(problem, run, settings, file_cost_terms(problem))
}

/// As [`run`], with the user's own `J_P` terms instead of the file's `cost` (summed, weighted by
/// the problem's `cost_weight`; see [`GraspNlp::with_cost_terms`]). The run works in the
/// problem's internal units ([`crate::grasp::scale`]): the terms see contact points in units of
/// the characteristic length. A term that panics inside an evaluation ends the run as `failed`
/// with the panic's message in [`RunOutcome::failure`] (the solver catches it at the C
/// boundary).
pub fn run_with_terms(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
) -> RunOutcome {
    let scale = Scale::of(problem);
    let internal = scale.to_internal(problem);
    // Auto mode: this run's assignment of contacts, drawn from the objects' candidates.
    if internal.objects.iter().any(|o| o.auto.is_some()) {
        let plan = auto::plan(&internal, &settings.auto);
        if let Some(why) = plan.infeasible(&internal, &settings.auto) {
            return RunOutcome {
                status: Status::Infeasible,
                ..RunOutcome::failed(problem, run, why)
            };
        }
        let choice = auto::assign(&plan, problem.seed, run, settings.auto.strategy);
        return run_assigned_internal(&scale, internal, run, settings, terms, &choice);
    }
    let mut outcome = run_internal(&internal, run, settings, terms, &[]);
    outcome.convert_to_file_units(&scale);
    outcome
}

/// As [`run_with_terms`] on a problem with objects in auto mode, with the candidate index of
/// each auto object given (`choice[k]`, an index into [`auto::plan`]'s list of object `k`;
/// `None` for hand-placed objects) instead of drawn by the settings' strategy: the outer
/// loop of [`auto::rounds`] chooses them from earlier runs' results. A problem without auto
/// objects runs as [`run_with_terms`]; an index out of range is the best candidate.
pub fn run_assigned(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
    choice: &[Option<usize>],
) -> RunOutcome {
    let scale = Scale::of(problem);
    let internal = scale.to_internal(problem);
    if !internal.objects.iter().any(|o| o.auto.is_some()) {
        return run_with_terms(problem, run, settings, terms);
    }
    let plan = auto::plan(&internal, &settings.auto);
    if let Some(why) = plan.infeasible(&internal, &settings.auto) {
        return RunOutcome {
            status: Status::Infeasible,
            ..RunOutcome::failed(problem, run, why)
        };
    }
    run_assigned_internal(&scale, internal, run, settings, terms, choice)
}

/// The run of `internal` (the problem in internal units, its plan computed) with candidate
/// `choice`, its start from the screen ([`StartHint`]); the outcome in file units.
fn run_assigned_internal(
    scale: &Scale,
    internal: GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
    choice: &[Option<usize>],
) -> RunOutcome {
    let plan = auto::plan(&internal, &settings.auto);
    let choice: Vec<Option<usize>> = plan
        .objects
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let n = c.as_ref()?.len();
            (n > 0).then(|| {
                choice
                    .get(k)
                    .copied()
                    .flatten()
                    .filter(|&i| i < n)
                    .unwrap_or(0)
            })
        })
        .collect();
    let hints: Vec<Option<StartHint>> = plan
        .objects
        .iter()
        .zip(&choice)
        .map(|(c, i)| {
            let cand = c.as_ref()?.get((*i)?)?;
            Some(StartHint {
                theta: cand.theta,
                t: cand.contacts.iter().map(|c| c.t).collect(),
            })
        })
        .collect();
    let internal = auto::resolve(&internal, &plan, &choice);
    let mut outcome = run_internal(&internal, run, settings, terms, &hints);
    for (k, g) in outcome.grasps.iter_mut().enumerate() {
        g.contacts = auto::recorded(&internal, k);
    }
    outcome.convert_to_file_units(scale);
    outcome
}

/// [`run_with_terms`] on a problem already in internal units, with the screen's starts of
/// auto objects (`hints`, empty for none); the outcome in internal units.
fn run_internal(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
    hints: &[Option<StartHint>],
) -> RunOutcome {
    let clock = Instant::now();
    let start = make_start_from(problem, run, settings, hints);
    // A failed run keeps its start's report and grasps and its time.
    let failed =
        |start: StartReport, grasps: Vec<GraspRecord>, clock: Instant, why: String| RunOutcome {
            grasps,
            seconds: clock.elapsed().as_secs_f64(),
            start,
            ..RunOutcome::failed(problem, run, why)
        };
    let records = |grasps: &[ObjectGrasp], q: &[Option<f64>]| -> Vec<GraspRecord> {
        grasps
            .iter()
            .zip(q)
            .map(|(g, &quality)| GraspRecord {
                effector: g.effector,
                opening: g.opening,
                t: g.t.clone(),
                quality,
                contacts: None,
            })
            .collect()
    };
    let none = vec![None; start.grasps.len()];
    if !start.report.feasible {
        let why = start_failure(problem, &start.report, &start.grasps, &settings.nlp);
        return failed(start.report, records(&start.grasps, &none), clock, why);
    }
    let layout = crate::grasp::nlp::points::VariableLayout::new(problem);
    let mut x0 = vec![0.0; layout.len()];
    layout.write(&start.grasps, &mut x0);
    let mut nlp = match GraspNlp::with_cost_terms(problem, &settings.nlp, x0, terms) {
        Ok(n) => n,
        Err(e) => {
            let why = format!("the NLP could not be set up: {e}");
            return failed(start.report, records(&start.grasps, &none), clock, why);
        }
    };
    let solver = Solver::new(solver_options(&settings.nlp));
    let mut stall =
        StallDetector::new(StallSettings::default()).with_best_feasible(nlp.best_feasible_handle());
    let result = match solver.solve(&mut nlp, Some(&mut stall)) {
        Ok(r) => r,
        Err(e) => {
            let why = format!("the solver stopped: {e}");
            return failed(start.report, records(&start.grasps, &none), clock, why);
        }
    };
    // The answer: Ipopt's last iterate, or the cheapest feasible point evaluated on the way
    // when that is better (on the non-smooth ridges the last iterate is often a zigzag's
    // infeasible side, see `crate::nlp::stall`). Both are put inside the variable bounds
    // (Ipopt evaluates trial points up to its `bound_relax_factor` outside them) and measured
    // exactly (Eq. (3.3)).
    let mut candidates = vec![result.x.clone()];
    if let Some((x, _)) = nlp.best_feasible() {
        candidates.push(x.to_vec());
    }
    let n = candidates[0].len();
    let (mut lower, mut upper) = (vec![0.0; n], vec![0.0; n]);
    crate::nlp::NlpProblem::variable_bounds(&nlp, &mut lower, &mut upper);
    let tol = settings.nlp.constraint_tolerance;
    let meets = |c: Option<f64>, v: Option<f64>| c.is_some() && v.is_some_and(|v| v <= tol);
    let rank = |c: Option<f64>, v: Option<f64>| (!meets(c, v), c.unwrap_or(f64::INFINITY));
    // When Ipopt met its tolerance, its last iterate is the converged point: a trial point of
    // the last line searches is kept instead only when it is cheaper by more than
    // `CONVERGED_MARGIN` (relative), not for a last-digit difference.
    let converged = result.ipopt_status == IpoptStatus::SolveSucceeded;
    // (point, cost, violation, whether it is Ipopt's last iterate)
    type Candidate = (Vec<f64>, Option<f64>, Option<f64>, bool);
    let mut chosen: Option<Candidate> = None;
    for (index, mut x) in candidates.into_iter().enumerate() {
        for ((v, lo), hi) in x.iter_mut().zip(&lower).zip(&upper) {
            *v = v.clamp(*lo, *hi);
        }
        let cost = crate::nlp::NlpProblem::objective(&mut nlp, &x)
            .ok()
            .filter(|c| c.is_finite());
        let violation = nlp.max_violation(&x);
        let max_violation = violation.is_finite().then_some(violation);
        let better = chosen.as_ref().is_none_or(|(_, c, v, last)| {
            let keep_last = converged
                && *last
                && meets(*c, *v)
                && meets(cost, max_violation)
                && cost
                    .zip(*c)
                    .is_some_and(|(new, old)| old - new <= CONVERGED_MARGIN * old.abs().max(1.0));
            !keep_last && rank(cost, max_violation) < rank(*c, *v)
        });
        if better {
            chosen = Some((x, cost, max_violation, index == 0));
        }
    }
    let Some((x, cost, max_violation, last_iterate)) = chosen else {
        let why = "Ipopt returned no point".to_owned();
        return failed(start.report, records(&start.grasps, &none), clock, why);
    };
    // A feasible point that is not a converged one: the re-solve with the QPs' active sets
    // held ([`super::polish`]) replaces it when that finds a converged point of (3.4).
    let held = (settings.nlp.hold_active_set
        && !(converged && last_iterate)
        && meets(cost, max_violation))
    .then(|| {
        let c = cost.unwrap_or(f64::INFINITY);
        super::polish::polish(&mut nlp, &settings.nlp, &x, c, CONVERGED_MARGIN)
    });
    let mut iterations = result.iterations;
    let (polished, held) = match held {
        Some((answer, held_iterations)) => {
            let verdict = match &answer {
                Ok(p) => HeldVerdict::Accepted { round: p.round },
                Err(v) => v.clone(),
            };
            let report = HeldReport {
                verdict,
                iterations: held_iterations,
            };
            (answer.ok(), Some(report))
        }
        None => (None, None),
    };
    let (x, cost, max_violation, last_iterate, termination, result) = match polished {
        Some(p) => {
            iterations += held.as_ref().map_or(0, |h| h.iterations);
            let t = Termination::ipopt(p.result.ipopt_status);
            (p.x, Some(p.cost), Some(p.max_violation), true, t, p.result)
        }
        None => {
            let t = termination(result.ipopt_status, stall.verdict());
            (x, cost, max_violation, last_iterate, t, result)
        }
    };
    let grasps = nlp.layout().grasps(&x);
    let quality = nlp.object_metrics(&x);
    // The design's jaws (Sec. 3.1.2, steps 1-4, with the NLP's sweep length) and the exact
    // check of the whole design ([`verify_grasp_with`], the check `effopt verify` makes): the
    // status needs the non-jaw families to pass, the jaws are kept only when theirs pass.
    let sweep_length = settings
        .nlp
        .sweep_length
        .unwrap_or(settings.nlp.sweep_factor * max_diameter(problem));
    let (jaws, jaw_error, design_passes) = if cost.is_some() {
        let jaw_settings = JawSettings {
            sweep_length: Some(sweep_length),
            ..settings.jaws
        };
        let check = VerifySettings {
            tolerance: tol,
            sweep_length: Some(sweep_length),
        };
        match build_jaws(problem, &grasps, &jaw_settings) {
            Ok([a, b]) => {
                let jaws = [a.vertices, b.vertices];
                let v = verify_grasp_with(problem, &grasps, Some(&jaws), &check);
                let failing = failing_families(&v, true);
                let jaw_error = (!failing.is_empty()).then(|| {
                    format!(
                        "the jaw polygons built fail the check: {}",
                        failing.join(", ")
                    )
                });
                let jaws = jaw_error.is_none().then_some(jaws);
                (
                    jaws,
                    jaw_error,
                    failing_families(&v, false).is_empty() && v.errors.is_empty(),
                )
            }
            Err(e) => {
                let v = verify_grasp_with(problem, &grasps, None, &check);
                let passes = failing_families(&v, false).is_empty() && v.errors.is_empty();
                (None, Some(format!("no jaw polygons: {e}")), passes)
            }
        }
    } else {
        (None, None, false)
    };
    let passes = meets(cost, max_violation) && design_passes;
    let status = point_status(termination.rule, passes, last_iterate);
    let residuals = if last_iterate {
        Residuals::kkt(
            &mut nlp,
            &x,
            Multipliers {
                lambda: &result.lambda,
                z_lower: &result.z_lower,
                z_upper: &result.z_upper,
            },
        )
    } else {
        Residuals::primal_only(
            &mut nlp,
            &x,
            "the reported point is the cheapest feasible point evaluated during the solve, \
             not Ipopt's last iterate: Ipopt gives no multipliers for it",
        )
    };
    let failure = (!status.is_usable()).then(|| {
        failure_reason(
            status,
            &termination,
            cost,
            max_violation,
            tol,
            design_passes,
        )
    });
    let stats = nlp.stats();
    RunOutcome {
        run,
        status,
        termination,
        residuals,
        cost,
        max_violation,
        grasps: records(&grasps, &quality),
        jaws,
        jaw_error,
        iterations,
        linear_solver: Some(result.linear_solver),
        seconds: clock.elapsed().as_secs_f64(),
        qp_seconds: stats.qp_seconds,
        geometry_seconds: stats.geometry_seconds,
        start: start.report,
        failure,
        held,
    }
}

/// The counted families of `v` that failed: the jaw families when `jaws`, the others when not.
fn failing_families(v: &GraspVerification, jaws: bool) -> Vec<String> {
    let families = [
        ("contact clearance", &v.contact_clearance, false),
        ("edge positions", &v.edge_positions, false),
        ("grasp feasibility", &v.grasp_feasibility, false),
        ("torque robustness", &v.torque_robustness, false),
        ("jaw contacts", &v.jaw_contacts, true),
        ("jaw penetration", &v.jaw_penetration, true),
    ];
    families
        .into_iter()
        .filter(|(_, _, is_jaw)| *is_jaw == jaws)
        .filter_map(|(name, f, _)| {
            let f = f.as_ref()?;
            (f.counted && !f.passed).then(|| format!("{name} {:.3e}", f.violation))
        })
        .collect()
}

/// The stopping rule of a run from Ipopt's status and the stall detector's verdict (a stall
/// rule stops the solve through `User_Requested_Stop`, so its verdict wins).
pub fn termination(ipopt: IpoptStatus, verdict: Option<Stall>) -> Termination {
    match verdict {
        Some(Stall::NoStep) => Termination::by(StopRule::NoStep, ipopt),
        Some(Stall::Plateau) => Termination::by(StopRule::Plateau, ipopt),
        None => Termination::ipopt(ipopt),
    }
}

/// The status of a reported point ([`crate::nlp::classify`]): `solved` needs Ipopt's tolerance
/// met *at this point*, so a point other than Ipopt's last iterate that passes the exact check
/// is `feasible` even when Ipopt ended with `Solve_Succeeded`.
pub fn point_status(rule: StopRule, passes_exact_check: bool, last_iterate: bool) -> Status {
    match classify(rule, passes_exact_check) {
        Status::Solved if !last_iterate => Status::Feasible,
        s => s,
    }
}

/// Why a run's point is not usable, in words.
fn failure_reason(
    status: Status,
    termination: &Termination,
    cost: Option<f64>,
    max_violation: Option<f64>,
    tol: f64,
    design_passes: bool,
) -> String {
    let point = match (cost, max_violation) {
        (None, _) => "the cost cannot be evaluated at the reported point".to_owned(),
        (_, None) => "the swept shapes cannot be formed at the reported point".to_owned(),
        (_, Some(v)) if v > tol => format!(
            "the reported point violates Eq. (3.3) by {v:.3e} (tolerance {tol:.1e}, internal units)"
        ),
        _ if !design_passes => {
            "the reported design fails the exact check (see `effopt verify`)".to_owned()
        }
        _ => "the reported point passes the exact check".to_owned(),
    };
    format!("{status}: {}; {point}", termination.in_words())
}

/// Why no QP-feasible start was found, per object: whether any orientation can be feasible at
/// all (the contacts' friction cones), or only this start's attempts failed
/// ([`super::start::orientation_diagnosis`]).
fn start_failure(
    problem: &GraspProblem,
    report: &StartReport,
    grasps: &[ObjectGrasp],
    settings: &GraspSettings,
) -> String {
    let parts: Vec<String> = report
        .infeasible_objects
        .iter()
        .map(|&k| {
            let t = grasps.get(k).map(|g| g.t.as_slice()).unwrap_or(&[]);
            format!(
                "object {k}: {}",
                super::start::orientation_diagnosis(problem, k, t, settings)
            )
        })
        .collect();
    format!("no QP-feasible start: {}", parts.join("; "))
}

/// As [`run_with_terms`], with any panic outside the solver's callbacks (start construction,
/// reporting) caught as well: the run is `failed`, its [`RunOutcome::failure`] says so, and
/// the caller's other runs carry on.
pub fn run_isolated(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
) -> RunOutcome {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_with_terms(problem, run, settings, terms)
    })) {
        Ok(o) => o,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".to_owned());
            RunOutcome::failed(problem, run, format!("the run panicked: {msg}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_stall_rule_is_never_solved_and_solved_needs_the_last_iterate() {
        let plateau = termination(IpoptStatus::UserRequestedStop, Some(Stall::Plateau));
        assert_eq!(plateau.rule, StopRule::Plateau);
        assert_eq!(plateau.ipopt.as_deref(), Some("User_Requested_Stop"));
        assert_eq!(point_status(plateau.rule, true, false), Status::Feasible);
        assert_eq!(
            point_status(plateau.rule, false, true),
            Status::NotConverged
        );
        let no_step = termination(IpoptStatus::UserRequestedStop, Some(Stall::NoStep));
        assert_eq!(point_status(no_step.rule, true, true), Status::Feasible);
        let tol = termination(IpoptStatus::SolveSucceeded, None);
        assert_eq!(point_status(tol.rule, true, true), Status::Solved);
        assert_eq!(point_status(tol.rule, true, false), Status::Feasible);
        assert_eq!(point_status(tol.rule, false, true), Status::NotConverged);
        let acceptable = termination(IpoptStatus::SolvedToAcceptableLevel, None);
        assert_eq!(point_status(acceptable.rule, true, true), Status::Feasible);
        let error = termination(IpoptStatus::InvalidNumberDetected, None);
        assert_eq!(point_status(error.rule, false, true), Status::Failed);
        assert_eq!(point_status(error.rule, true, false), Status::Feasible);
    }
}
