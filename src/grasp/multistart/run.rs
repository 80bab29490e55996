//! One run of the multi-start: Ipopt on Problem (3.4) from the run's start, watched by
//! [`crate::nlp::stall`]; the reported point (Ipopt's last iterate or the cheapest feasible
//! point evaluated on the way, measured exactly) and its status.

use std::time::Instant;

use super::{make_start, MultistartSettings, RunOutcome, StartReport};
use crate::grasp::config::ObjectGrasp;
use crate::grasp::cost::{file_cost_terms, PlacementCost};
use crate::grasp::nlp::{GraspNlp, GraspSettings};
use crate::grasp::problem::GraspProblem;
use crate::grasp::solution::GraspRecord;
use crate::nlp::stall::{Stall, StallDetector, StallSettings};
use crate::nlp::{Solver, SolverOptions, Status};

/// The Ipopt options of a run.
pub fn solver_options(settings: &GraspSettings) -> SolverOptions {
    SolverOptions::default()
        .max_iterations(settings.max_iterations)
        .tolerance(settings.tolerance)
        .number("constr_viol_tol", settings.constraint_tolerance)
        .string("mu_strategy", "adaptive")
        // The metric and the swept signed distances are not smooth everywhere (Secs. 3.3-3.4):
        // end at a feasible point where the cost has stopped changing.
        .stall_acceptance(settings.constraint_tolerance, 1e-6, 1e-6, 10)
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
/// the problem's `cost_weight`; see [`GraspNlp::with_cost_terms`]). A term that panics inside
/// an evaluation ends the run as `failed` with the panic's message in
/// [`RunOutcome::failure`] (the solver catches it at the C boundary).
pub fn run_with_terms(
    problem: &GraspProblem,
    run: usize,
    settings: &MultistartSettings,
    terms: Vec<Box<dyn PlacementCost>>,
) -> RunOutcome {
    let clock = Instant::now();
    let start = make_start(problem, run, settings);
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
                effector: g.effector.to_array(),
                opening: g.opening,
                t: g.t.clone(),
                quality,
            })
            .collect()
    };
    let none = vec![None; start.grasps.len()];
    if !start.report.feasible {
        let why = format!(
            "no QP-feasible start for objects {:?}",
            start.report.infeasible_objects
        );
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
    let mut candidates = vec![result.x];
    if let Some((x, _)) = nlp.best_feasible() {
        candidates.push(x.to_vec());
    }
    let n = candidates[0].len();
    let (mut lower, mut upper) = (vec![0.0; n], vec![0.0; n]);
    crate::nlp::NlpProblem::variable_bounds(&nlp, &mut lower, &mut upper);
    let tol = settings.nlp.constraint_tolerance;
    let meets = |c: Option<f64>, v: Option<f64>| c.is_some() && v.is_some_and(|v| v <= tol);
    let rank = |c: Option<f64>, v: Option<f64>| (!meets(c, v), c.unwrap_or(f64::INFINITY));
    let mut chosen: Option<(Vec<f64>, Option<f64>, Option<f64>)> = None;
    for mut x in candidates {
        for ((v, lo), hi) in x.iter_mut().zip(&lower).zip(&upper) {
            *v = v.clamp(*lo, *hi);
        }
        let cost = crate::nlp::NlpProblem::objective(&mut nlp, &x)
            .ok()
            .filter(|c| c.is_finite());
        let violation = nlp.max_violation(&x);
        let max_violation = violation.is_finite().then_some(violation);
        let better = chosen
            .as_ref()
            .is_none_or(|(_, c, v)| rank(cost, max_violation) < rank(*c, *v));
        if better {
            chosen = Some((x, cost, max_violation));
        }
    }
    let Some((x, cost, max_violation)) = chosen else {
        let why = "Ipopt returned no point".to_owned();
        return failed(start.report, records(&start.grasps, &none), clock, why);
    };
    let grasps = nlp.layout().grasps(&x);
    let quality = nlp.object_metrics(&x);
    let status = final_status(result.status, stall.verdict(), meets(cost, max_violation));
    let failure =
        (status == Status::Failed).then(|| format!("Ipopt stopped with {:?}", result.ipopt_status));
    let stats = nlp.stats();
    RunOutcome {
        run,
        status,
        cost,
        max_violation,
        grasps: records(&grasps, &quality),
        iterations: result.iterations,
        seconds: clock.elapsed().as_secs_f64(),
        qp_seconds: stats.qp_seconds,
        geometry_seconds: stats.geometry_seconds,
        start: start.report,
        failure,
    }
}

/// The status of a run from Ipopt's status, the stall detector's verdict and whether the
/// reported point meets Eq. (3.3) within the tolerance (with a finite cost):
/// - `solved` when the point is feasible and Ipopt converged (to `tol` or by the stall
///   acceptance of [`solver_options`]) or the detector found a plateau;
/// - `not_converged` for a stuck line search, for a convergence claim (Ipopt's or a plateau's)
///   whose point fails the exact check, and when Ipopt failed or declared local infeasibility
///   but a feasible point was found on the way (the run produced a design; it did not end
///   well);
/// - otherwise Ipopt's own status (`not_converged`, `infeasible`, `failed`, ...).
pub fn final_status(ipopt: Status, verdict: Option<Stall>, feasible: bool) -> Status {
    match (ipopt, verdict) {
        (_, Some(Stall::NoStep)) => Status::NotConverged,
        (_, Some(Stall::Plateau)) | (Status::Solved, None) if feasible => Status::Solved,
        (Status::Solved, _) | (_, Some(Stall::Plateau)) => Status::NotConverged,
        (Status::Failed | Status::Infeasible, None) if feasible => Status::NotConverged,
        (other, None) => other,
    }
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
    fn the_final_status_table() {
        use Stall::{NoStep, Plateau};
        use Status::*;
        let cases = [
            // (Ipopt, verdict, feasible) -> status
            (Solved, None, true, Solved),
            (Solved, None, false, NotConverged),
            (Interrupted, Some(Plateau), true, Solved),
            (Interrupted, Some(Plateau), false, NotConverged),
            (Interrupted, Some(NoStep), true, NotConverged),
            (Interrupted, Some(NoStep), false, NotConverged),
            (NotConverged, None, true, NotConverged),
            (NotConverged, None, false, NotConverged),
            (Failed, None, true, NotConverged),
            (Failed, None, false, Failed),
            (Infeasible, None, true, NotConverged),
            (Infeasible, None, false, Infeasible),
            (TimeLimit, None, false, TimeLimit),
        ];
        for (ipopt, verdict, feasible, want) in cases {
            assert_eq!(
                final_status(ipopt, verdict, feasible),
                want,
                "{ipopt:?} {verdict:?} feasible {feasible}"
            );
        }
    }
}
