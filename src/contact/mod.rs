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
//! See `constraints.rs`: continuity rows (full parameterization only; redundant ones left out
//! when `N_c > N_d`), one signed-distance row per (contact point, member) pair chosen by
//! constraint generation (`pairs.rs`, `driver.rs`; each depends on two poses), squared speed
//! rows, linear turn-rate rows. docs/contact-solver.md explains the formulation.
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
//! assert!(solution.effector[10].theta < 0.0);
//! let check = contact::verify::verify(&problem, &solution).unwrap();
//! assert!(check.passed_for(&problem));
//! ```

pub mod budget;
pub mod constraints;
pub mod costs;
pub mod determined;
mod driver;
pub(crate) mod exact;
pub(crate) mod guess;
mod hessian;
pub(crate) mod kinematics;
pub mod layout;
pub(crate) mod member_sdf;
pub mod nlp;
pub(crate) mod pairs;
pub mod problem;
pub mod robustness;
pub mod samples;
pub mod scale;
pub mod solution;
pub(crate) mod validate;
pub mod verify;

use thiserror::Error;

pub use problem::{
    Contact, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, Parameterization,
    SolverSpec, Step,
};
pub use solution::ContactSolution;

use crate::geometry::composite::Smoothing;
use crate::nlp::{IpoptStatus, Observer, OptionValue, SolverError};
use constraints::Violations;
use costs::CostFunction;
use layout::{LayoutError, ReducedOptions};

/// Errors of the contact module.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ContactError {
    /// The problem violates an invariant of [`ContactProblem`] ([`ContactProblem::validate`];
    /// the message is the file loader's: the field, what is wrong, what was expected).
    #[error("invalid contact problem: {0}")]
    InvalidProblem(#[from] crate::problem::ProblemError),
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
    /// The NLP would be larger than the solver accepts (refused before it is allocated).
    #[error("the problem is too large: {what} would be {size}, the limit is {limit}")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// Its size.
        size: usize,
        /// The limit.
        limit: usize,
    },
    /// [`nlp::ContactNlp::new`] was stopped by its [`budget::StopCheck`] while it chose the
    /// pairs (the solve functions report a stopped solve through the solution's status
    /// instead).
    #[error("stopped while the NLP was built ({0:?})")]
    Stopped(budget::StopCause),
    /// The problem could not be mapped to internal units (see [`scale`]).
    #[error("the problem cannot be put in internal units: {reason}")]
    Scale {
        /// What failed.
        reason: String,
    },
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
    /// When the cost is of the motion alone, first solve the relaxed problem without the
    /// object's non-penetration rows (see `contact::driver::relaxed`); a relaxed optimum that
    /// passes the exact check ends the solve, otherwise the pair form runs from the initial
    /// guess. Default `true`.
    pub relaxed_first: bool,
    /// Give Ipopt the exact Hessian of the Lagrangian where it is available (the full
    /// parameterization, built-in cost terms); `false` uses limited-memory quasi-Newton
    /// everywhere. Default `true`.
    pub exact_hessian: bool,
    /// The sizes past which the NLP is refused before it is built (see [`budget`]). Default
    /// [`budget::SizeLimits::default`].
    pub limits: budget::SizeLimits,
    /// The stop flag and deadline polled while the NLP is built and its pairs chosen, and
    /// between constraint-generation rounds; a stop there ends the solve with status
    /// `interrupted` or `time_limit` and the best point seen so far (the initial guess when
    /// Ipopt has not run). Ipopt's iterations are watched by the observer. Default: never.
    pub stop: budget::StopCheck,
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
            relaxed_first: true,
            exact_hessian: true,
            limits: budget::SizeLimits::default(),
            stop: budget::StopCheck::default(),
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
    /// Whether the exact Hessian was given to Ipopt (else limited-memory quasi-Newton).
    pub exact_hessian: bool,
    /// Constraint-generation rounds (Ipopt solves of the pair form, see `pairs.rs`).
    pub rounds: usize,
    /// (point, member) pair rows of the last round.
    pub pairs: usize,
    /// Continuity rows left out as redundant (more contacts than DOFs).
    pub dropped_continuity: usize,
    /// Why the status is what it is, when the status alone does not say (for example the
    /// continuity equations that cannot all hold).
    pub reason: Option<String>,
    /// True when the reported point is the best feasible point evaluated, not Ipopt's last
    /// iterate.
    pub best_feasible: bool,
}

/// Solves `problem` (Problem (2.3)) and returns the contract's solution.
///
/// # Errors
/// [`ContactError::InvalidProblem`] for a problem that fails [`ContactProblem::validate`]
/// (with the file loader's message); see [`ContactError`] for the others. A solve that ends
/// without converging is not an error (its status
/// says so).
pub fn solve(
    problem: &ContactProblem,
    options: &SolveOptions,
    observer: Option<&mut dyn Observer>,
) -> Result<ContactSolution, ContactError> {
    solve_with_costs(problem, options, Vec::new(), observer).map(|o| o.solution)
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
    observer: Option<&mut dyn Observer>,
) -> Result<ContactOutcome, ContactError> {
    problem.validate()?;
    // Solved in internal units, reported in the file's (see `scale`).
    let scale = scale::ContactScale::of(problem);
    let internal = scale.to_internal(problem)?;
    let mut inner = options.clone();
    inner.smoothed_first = options
        .smoothed_first
        .map(|s| scale.smoothing_to_internal(s));
    let mut outcome = driver::solve_problem(&internal, &inner, extra, observer)?;
    let l = scale.length;
    let mut solution = scale.solution_to_file(&outcome.solution);
    if solution.reason.is_some() {
        // The reason's figures in the file's units; the status stays the internal check's.
        let mut file = solution.clone();
        let tolerance = problem.solver.tolerance * l;
        file.conclude(
            solution.termination.clone(),
            tolerance,
            outcome.best_feasible,
        );
        let remark = outcome.reason.as_ref();
        let kept = remark.filter(|r| solution.reason.as_ref().is_some_and(|w| w.ends_with(*r)));
        solution.reason = match (file.reason, kept) {
            (Some(why), Some(r)) => Some(format!("{why}; {r}")),
            (why, _) => why.or(solution.reason),
        };
    }
    outcome.solution = solution;
    let v = &mut outcome.violations;
    // Lengths; a rate excess in angle counts as its arc at radius `l` (see `scale`).
    v.continuity *= l;
    v.non_penetration *= l;
    v.obstacles *= l;
    v.rates *= l;
    Ok(outcome)
}
