//! Contact-trajectory effector design, thesis Chapter 2: given an object's trajectory and the
//! contact points and tangents the effector must meet over time, find the effector's motion
//! (and with it the shape of its contact surfaces) by solving Problem (2.3) with Ipopt.
//!
//! - [`problem`]: the typed problem (plain data; build it in code or read it with `crate::io`);
//! - [`layout`]: the full and reduced parameterizations of Sec. 2.4;
//! - [`constraints`](self#constraint-families): continuity (2.1), non-penetration (2.2), obstacles (2.3d), rates (2.3e-f);
//! - [`costs`]: the built-in terms and the [`costs::CostFunction`] trait for your own;
//! - [`nlp`]: the assembled [`crate::nlp::NlpProblem`];
//! - [`solution`], [`verify`]: the contract's `solution.json` and its independent check.
//!
//! # Constraint families
//! See `constraints.rs`: continuity rows (full parameterization only), signed-distance rows
//! (declared dense in the poses: any step's snapshot can own the closest feature), squared
//! speed rows, linear turn-rate rows.
//!
//! # Solving a problem built in code
//! A wall translating away from a pivot; the effector may only rotate about the pivot and must
//! touch the wall at a constant contact angle: the rock-climbing cam of Sec. 2.5.1.
//! ```
//! use std::sync::Arc;
//! use effopt::contact::{self, Contact, ContactProblem, DofSet, EffectorSpec, SolverSpec, Step};
//! use effopt::geometry::{Polygon, Pose};
//! use effopt::nlp::Status;
//! use nalgebra::{Point2, Vector2};
//!
//! let alpha: f64 = 0.35; // contact angle
//! let wall = Arc::new(Polygon::new(vec![
//!     Point2::new(0.0, -2.0), Point2::new(1.0, -2.0), Point2::new(1.0, 3.0), Point2::new(0.0, 3.0),
//! ]).unwrap());
//! let steps = (0..=10).map(|k| {
//!     let x = 1.0 + 0.08 * k as f64; // the wall's face at x, moving right
//!     Step {
//!         object: wall.clone(),
//!         pose: Pose::new(x, 0.0, 0.0),
//!         h: 1.0,
//!         contacts: vec![Contact {
//!             point_o: Point2::new(0.0, x * alpha.tan()),
//!             tangent_o: Vector2::new(0.0, 1.0),
//!         }],
//!     }
//! }).collect();
//! let problem = ContactProblem {
//!     name: Some("cam".into()),
//!     effector: EffectorSpec {
//!         dofs: DofSet { x: false, y: false, theta: true },
//!         start: Pose::identity(),
//!         fix_start: true,
//!         max_speed: None,
//!         max_turn_rate: None,
//!     },
//!     steps,
//!     obstacles: vec![],
//!     cost: vec![],
//!     solver: SolverSpec::default(),
//! };
//! let solution = contact::solve(&problem, &contact::SolveOptions::default(), None).unwrap();
//! assert_eq!(solution.status, Status::Solved);
//! // The effector turns backwards as the wall recedes (a logarithmic spiral).
//! assert!(solution.effector[10][2] < 0.0);
//! let check = contact::verify::verify(&problem, &solution).unwrap();
//! assert!(check.passed(1e-8));
//! ```

pub mod constraints;
pub mod costs;
pub(crate) mod guess;
pub(crate) mod kinematics;
pub mod layout;
pub mod nlp;
pub mod problem;
pub mod samples;
pub mod solution;
pub mod verify;

use std::time::Instant;

use thiserror::Error;

pub use problem::{
    Contact, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, Parameterization,
    SolverSpec, Step,
};
pub use solution::ContactSolution;

use crate::geometry::composite::{SdfSettings, Smoothing};
use crate::nlp::residuals::Multipliers;
use crate::nlp::{
    IpoptStatus, Observer, OptionValue, Residuals, SolverError, SolverOptions, Status, Termination,
};
use constraints::Violations;
use costs::CostFunction;
use layout::{LayoutError, ReducedOptions};
use nlp::{ContactNlp, NlpSettings};

/// Errors of the contact module.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ContactError {
    /// The problem violates an invariant of [`ContactProblem`].
    #[error("invalid contact problem: {reason}")]
    InvalidProblem {
        /// Which invariant.
        reason: String,
    },
    /// `initial_guess` does not have `N_t + 1` poses.
    #[error("initial_guess has {got} poses, expected N_t + 1 = {expected}")]
    InitialGuessLength {
        /// `N_t + 1`.
        expected: usize,
        /// The given count.
        got: usize,
    },
    /// The parameterization could not be built.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// Ipopt could not be run.
    #[error(transparent)]
    Solver(#[from] SolverError),
    /// A solution's lists do not match the problem's sizes.
    #[error("the solution does not fit the problem: {reason}")]
    SolutionShape {
        /// What does not fit.
        reason: String,
    },
}

/// Settings of [`solve`] beyond the problem's own `[solver]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// Overrides the problem's parameterization when set. Default `None`.
    pub parameterization: Option<Parameterization>,
    /// Settings of the reduced parameterization. Default [`ReducedOptions::default`].
    pub reduced: ReducedOptions,
    /// Make the initial guess continuity-feasible before the solve (see `guess.rs`). Default
    /// `true`.
    pub project_initial_guess: bool,
    /// Let Ipopt print its iteration table (the library prints nothing otherwise). Default
    /// `false`.
    pub verbose: bool,
    /// When a solve may end at a feasible point where Ipopt's progress has stalled (see
    /// [`Acceptance`]); `None` keeps Ipopt's own acceptable-point rules. Default
    /// `Some(Acceptance::default())`.
    pub acceptance: Option<Acceptance>,
    /// Extra Ipopt options, applied last. Default none.
    pub ipopt: Vec<(String, OptionValue)>,
    /// An Ipopt option file read on purpose (see [`crate::nlp::SolverOptions::option_file`]);
    /// its options are set after every other. Default `None`: no option file is read (not
    /// even `./ipopt.opt`).
    pub ipopt_option_file: Option<std::path::PathBuf>,
    /// A continuation: when set, first solve with the non-penetration and obstacle signed
    /// distances smoothed this way (C1 across the SDF's ridges, Sec. 2.7; see
    /// [`crate::geometry::composite::Smoothing`]), then re-solve with the exact SDF from that
    /// motion. The reported solution, its status and `verify` always use the exact SDF; the
    /// iterations of both solves are summed. Default `None` (exact only).
    pub smoothed_first: Option<Smoothing>,
}

/// Termination at a stalled feasible point.
///
/// The signed distances are not differentiable on ridges (Sec. 2.7, Appendix A): at a
/// solution where a non-penetration row is active on a ridge, or where `J_d` itself sits on
/// one, the KKT conditions cannot be met to a tight tolerance and Ipopt's dual infeasibility
/// stalls while the iterate no longer moves. Ipopt's "acceptable point" test is set up to stop
/// there: the constraint violation within the problem's tolerance, complementarity within
/// [`Acceptance::complementarity`], and the relative objective change below
/// [`Acceptance::objective_change`] for [`Acceptance::iterations`] consecutive iterations
/// (dual infeasibility is not required to vanish). Such an ending is reported by Ipopt as
/// `Solved_To_Acceptable_Level` and becomes `solved` only if our own `max_violation` is within
/// tolerance too.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acceptance {
    /// Consecutive acceptable iterations required (`acceptable_iter`). Default 10.
    pub iterations: usize,
    /// Relative objective change per iteration (`acceptable_obj_change_tol`). Default 1e-6
    /// (on the square slide, whose J_d objective is itself a sum of signed distances, 1e-9
    /// needs over 6000 iterations and ends at a worse objective than 1e-6 at ~1300).
    pub objective_change: f64,
    /// Complementarity (`acceptable_compl_inf_tol`). Default 1e-6.
    pub complementarity: f64,
}

impl Default for Acceptance {
    fn default() -> Self {
        Self {
            iterations: 10,
            objective_change: 1e-6,
            complementarity: 1e-6,
        }
    }
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            parameterization: None,
            reduced: ReducedOptions::default(),
            project_initial_guess: true,
            verbose: false,
            acceptance: Some(Acceptance::default()),
            ipopt: Vec::new(),
            ipopt_option_file: None,
            smoothed_first: None,
        }
    }
}

/// A solve's solution with the figures that are not part of `solution.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactOutcome {
    /// The contract's solution.
    pub solution: ContactSolution,
    /// The worst violation of each family at the final iterate.
    pub violations: Violations,
    /// The parameterization of the reported solution (`Full` or `Reduced`; an `Auto` solve
    /// may have tried the other one first, see [`nlp::resolve_parameterization`]).
    pub parameterization: Parameterization,
    /// Ipopt's own return code.
    pub ipopt_status: IpoptStatus,
    /// NLP variables.
    pub variables: usize,
    /// NLP constraints.
    pub constraints: usize,
    /// Non-zeros declared in the constraint Jacobian.
    pub jacobian_nonzeros: usize,
    /// Wall time inside Ipopt, seconds.
    pub ipopt_seconds: f64,
    /// Wall time inside our callbacks, seconds.
    pub callback_seconds: f64,
}

/// Solves `problem` (Problem (2.3)) and returns the contract's solution.
///
/// # Errors
/// See [`ContactError`]; a solve that ends without converging is not an error (its status
/// says so).
pub fn solve(
    problem: &ContactProblem,
    options: &SolveOptions,
    observer: Option<&mut dyn Observer>,
) -> Result<ContactSolution, ContactError> {
    solve_with_costs(problem, options, Vec::new(), observer).map(|o| o.solution)
}

fn validate(problem: &ContactProblem) -> Result<(), ContactError> {
    let bad = |reason: String| Err(ContactError::InvalidProblem { reason });
    if problem.steps.len() < 2 {
        return bad(format!(
            "{} steps given, at least 2 needed",
            problem.steps.len()
        ));
    }
    let n_c = problem.num_contacts();
    if n_c == 0 {
        return bad("no contacts at step 0".into());
    }
    if problem.effector.dofs.count() == 0 {
        return bad("the effector has no DOFs".into());
    }
    for (k, s) in problem.steps.iter().enumerate() {
        if s.contacts.len() != n_c {
            return bad(format!(
                "step {k} has {} contacts, step 0 has {n_c}",
                s.contacts.len()
            ));
        }
        if k > 0 && !(s.h > 0.0 && s.h.is_finite()) {
            return bad(format!("step {k} has h = {}, must be > 0", s.h));
        }
        if s.contacts
            .iter()
            .any(|c| c.tangent_o.norm().is_nan() || c.tangent_o.norm() <= 0.0)
        {
            return bad(format!("step {k} has a zero contact tangent"));
        }
    }
    Ok(())
}

/// [`solve`] with extra user cost terms (`(weight, term)`, added to the problem's own) and the
/// figures of [`ContactOutcome`].
///
/// # Errors
/// See [`ContactError`].
pub fn solve_with_costs(
    problem: &ContactProblem,
    options: &SolveOptions,
    extra: Vec<(f64, &dyn CostFunction)>,
    mut observer: Option<&mut dyn Observer>,
) -> Result<ContactOutcome, ContactError> {
    let started = Instant::now();
    validate(problem)?;
    // The options' smoothing wins over the file's `[solver] smoothing`.
    let smoothed_first = options.smoothed_first.or(problem
        .solver
        .smoothing
        .map(|radius| Smoothing::SoftMin { radius }));
    if let Some(smoothing) = smoothed_first {
        // The smoothed solve's motion (whatever its status: its feasibility is the exact
        // solve's business) warm-starts the exact one.
        let smooth_opts = SolveOptions {
            smoothed_first: None,
            ..options.clone()
        };
        let first = solve_sdf(
            problem,
            &smooth_opts,
            SdfSettings { smoothing },
            extra.clone(),
            observer.as_deref_mut(),
        )?;
        let mut warm = problem.clone();
        warm.solver.initial_guess = Some(
            first
                .solution
                .effector
                .iter()
                .map(|a| crate::geometry::Pose::from_array(*a))
                .collect(),
        );
        let mut out = solve_sdf(&warm, &smooth_opts, SdfSettings::default(), extra, observer)?;
        out.solution.iterations += first.solution.iterations;
        out.solution.seconds = started.elapsed().as_secs_f64();
        return Ok(out);
    }
    let mut out = solve_sdf(problem, options, SdfSettings::default(), extra, observer)?;
    out.solution.seconds = started.elapsed().as_secs_f64();
    Ok(out)
}

/// [`solve_with_costs`] with the given signed-distance settings (one or two Ipopt solves: see
/// the `Auto` retry).
fn solve_sdf<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    sdf: SdfSettings,
    extra: Vec<(f64, &dyn CostFunction)>,
    mut observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<ContactOutcome, ContactError> {
    let requested = options
        .parameterization
        .unwrap_or(problem.solver.parameterization);
    let first_param = nlp::resolve_parameterization(problem, requested);
    let first = solve_once(
        problem,
        options,
        first_param,
        sdf,
        extra.clone(),
        observer.as_deref_mut(),
    )?;
    let n_d = problem.effector.dofs.count();
    let n_c = problem.num_contacts();
    let other = match first_param {
        Parameterization::Reduced => Some(Parameterization::Full),
        _ if n_d > n_c || (n_d == n_c && !problem.effector.fix_start) => {
            Some(Parameterization::Reduced)
        }
        _ => None,
    };
    let retry = requested == Parameterization::Auto
        && !first.solution.status.is_usable()
        && !matches!(
            first.solution.status,
            Status::Interrupted | Status::TimeLimit
        );
    let mut best = first;
    if let (true, Some(second_param)) = (retry, other) {
        // Warm start: the first attempt's motion as the initial guess.
        let mut warm = problem.clone();
        warm.solver.initial_guess = Some(
            best.solution
                .effector
                .iter()
                .map(|a| crate::geometry::Pose::from_array(*a))
                .collect(),
        );
        if let Ok(second) = solve_once(&warm, options, second_param, sdf, extra, observer) {
            let iterations = best.solution.iterations + second.solution.iterations;
            let better = second.solution.status.is_usable()
                || (!best.solution.status.is_usable()
                    && second.solution.max_violation < best.solution.max_violation);
            if better {
                best = second;
            }
            best.solution.iterations = iterations;
        }
    }
    Ok(best)
}

/// One Ipopt solve of `problem` in `parameterization` (a retry passes a copy of the problem
/// whose `initial_guess` is the first attempt's motion).
fn solve_once<'o>(
    problem: &ContactProblem,
    options: &SolveOptions,
    parameterization: Parameterization,
    sdf: SdfSettings,
    extra: Vec<(f64, &dyn CostFunction)>,
    observer: Option<&mut (dyn Observer + 'o)>,
) -> Result<ContactOutcome, ContactError> {
    let extra_is_empty = extra.is_empty();
    let settings = NlpSettings {
        parameterization,
        reduced: options.reduced.clone(),
        project_initial_guess: options.project_initial_guess,
        sdf,
    };
    let mut nlp = ContactNlp::new(problem, &settings, extra)?;
    use crate::nlp::NlpProblem;
    let (variables, constraints) = (nlp.num_variables(), nlp.num_constraints());
    let jacobian_nonzeros = nlp.jacobian_structure().len();
    let tol = problem.solver.tolerance;
    // Ipopt's `tol` bounds the scaled optimality error; the contract's max_violation is
    // unscaled, so the constraint tolerance is set to the same value, and inequality bounds
    // are not relaxed (a relaxed bound would let phi end slightly negative).
    let mut opts = SolverOptions::default()
        .max_iterations(problem.solver.max_iterations)
        .tolerance(tol)
        .number("constr_viol_tol", tol)
        .number("bound_relax_factor", 0.0)
        .string("mu_strategy", "adaptive")
        .verbose(options.verbose);
    // With a constant cost every feasible point is optimal: complementarity is irrelevant and
    // the solve may stop at the first feasible iterate.
    let feasibility_only = extra_is_empty
        && problem
            .cost
            .iter()
            .all(|t| t.weight == 0.0 || matches!(t.kind, CostKind::Constant));
    if let Some(a) = options.acceptance {
        let compl = if feasibility_only {
            1e20
        } else {
            a.complementarity
        };
        opts = opts
            .number("acceptable_tol", 1e20)
            .number("acceptable_dual_inf_tol", 1e20)
            .number("acceptable_constr_viol_tol", tol)
            .number("acceptable_compl_inf_tol", compl)
            .number("acceptable_obj_change_tol", a.objective_change)
            .integer(
                "acceptable_iter",
                i32::try_from(a.iterations).unwrap_or(i32::MAX),
            );
    }
    for (name, value) in &options.ipopt {
        opts = match value {
            OptionValue::Str(s) => opts.string(name, s),
            OptionValue::Num(v) => opts.number(name, *v),
            OptionValue::Int(v) => opts.integer(name, *v),
        };
    }
    if let Some(path) = &options.ipopt_option_file {
        opts = opts.option_file(path);
    }
    let observer = observer.map(|o| o as &mut dyn Observer);
    let result = crate::nlp::Solver::new(opts).solve(&mut nlp, observer)?;
    let from_start = nlp.evaluate(&result.x).is_err();
    let mut written = result.x.clone();
    if from_start {
        // The final iterate cannot be evaluated (a failed solve): report the start instead.
        written = nlp.initial_x().to_vec();
        nlp.evaluate(&written).map_err(|e| {
            ContactError::Layout(LayoutError::Propagation {
                step: 0,
                reason: e.reason,
            })
        })?;
    }
    let violations = nlp.violations();
    let kin = kinematics::Kinematics::new(problem);
    let mut solution = ContactSolution::from_state(&kin, nlp.state());
    // The objective at the written point: Ipopt leaves its output at 0 when it fails before
    // its last iterate (an invalid option, an exception), and the point may be the start.
    solution.objective = nlp.objective(&written).unwrap_or(f64::NAN);
    solution.iterations = result.iterations;
    solution.max_violation = violations.max();
    solution.residuals = if from_start {
        Residuals::primal_only(&mut nlp, &written, "the written point is the initial guess")
    } else {
        let m = Multipliers {
            lambda: &result.lambda,
            z_lower: &result.z_lower,
            z_upper: &result.z_upper,
        };
        Residuals::kkt(&mut nlp, &result.x, m)
    };
    solution.conclude(Termination::ipopt(result.ipopt_status), tol, from_start);
    Ok(ContactOutcome {
        solution,
        violations,
        parameterization,
        ipopt_status: result.ipopt_status,
        variables,
        constraints,
        jacobian_nonzeros,
        ipopt_seconds: result.seconds,
        callback_seconds: result.callback_seconds,
    })
}
