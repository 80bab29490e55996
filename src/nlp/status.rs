//! The termination model: Ipopt's own return codes, the stopping rule that ended a solve, the
//! residuals at the reported point, and the seven statuses of effopt's solution files.
//!
//! One rule decides every status ([`classify`]): `solved` only for a point that met Ipopt's
//! own tolerance (`Solve_Succeeded`) *and* passes the caller's exact check of the constraints;
//! `feasible` for a point that passes the exact check but whose solve ended by another rule
//! (Ipopt's acceptable-level test, a stall rule, the iteration cap, a time limit, even an Ipopt
//! failure after a feasible point was found); otherwise the rule's own word (`not_converged`,
//! `infeasible`, `interrupted`, `time_limit`, `failed`). A stop on request stays `interrupted`
//! whatever the point: the user asked for it.

use serde::{Deserialize, Serialize};

/// Every return code of Ipopt 3.11's `ApplicationReturnStatus`, plus `Unknown` for a code
/// outside the enum (the bindings use a newtype, so such a code is not undefined behaviour).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum IpoptStatus {
    /// `Solve_Succeeded` (0).
    SolveSucceeded,
    /// `Solved_To_Acceptable_Level` (1).
    SolvedToAcceptableLevel,
    /// `Infeasible_Problem_Detected` (2).
    InfeasibleProblemDetected,
    /// `Search_Direction_Becomes_Too_Small` (3).
    SearchDirectionBecomesTooSmall,
    /// `Diverging_Iterates` (4).
    DivergingIterates,
    /// `User_Requested_Stop` (5): the observer asked to stop (or a callback panicked).
    UserRequestedStop,
    /// `Feasible_Point_Found` (6).
    FeasiblePointFound,
    /// `Maximum_Iterations_Exceeded` (-1).
    MaximumIterationsExceeded,
    /// `Restoration_Failed` (-2).
    RestorationFailed,
    /// `Error_In_Step_Computation` (-3).
    ErrorInStepComputation,
    /// `Maximum_CpuTime_Exceeded` (-4).
    MaximumCpuTimeExceeded,
    /// `Not_Enough_Degrees_Of_Freedom` (-10).
    NotEnoughDegreesOfFreedom,
    /// `Invalid_Problem_Definition` (-11).
    InvalidProblemDefinition,
    /// `Invalid_Option` (-12).
    InvalidOption,
    /// `Invalid_Number_Detected` (-13).
    InvalidNumberDetected,
    /// `Unrecoverable_Exception` (-100).
    UnrecoverableException,
    /// `NonIpopt_Exception_Thrown` (-101).
    NonIpoptExceptionThrown,
    /// `Insufficient_Memory` (-102).
    InsufficientMemory,
    /// `Internal_Error` (-199).
    InternalError,
    /// A code this version does not define.
    Unknown(i32),
}

impl IpoptStatus {
    /// Ipopt's own name of the code (`"Solve_Succeeded"`, ...; `"Unknown"` outside the enum).
    pub fn name(self) -> &'static str {
        use IpoptStatus::*;
        match self {
            SolveSucceeded => "Solve_Succeeded",
            SolvedToAcceptableLevel => "Solved_To_Acceptable_Level",
            InfeasibleProblemDetected => "Infeasible_Problem_Detected",
            SearchDirectionBecomesTooSmall => "Search_Direction_Becomes_Too_Small",
            DivergingIterates => "Diverging_Iterates",
            UserRequestedStop => "User_Requested_Stop",
            FeasiblePointFound => "Feasible_Point_Found",
            MaximumIterationsExceeded => "Maximum_Iterations_Exceeded",
            RestorationFailed => "Restoration_Failed",
            ErrorInStepComputation => "Error_In_Step_Computation",
            MaximumCpuTimeExceeded => "Maximum_CpuTime_Exceeded",
            NotEnoughDegreesOfFreedom => "Not_Enough_Degrees_Of_Freedom",
            InvalidProblemDefinition => "Invalid_Problem_Definition",
            InvalidOption => "Invalid_Option",
            InvalidNumberDetected => "Invalid_Number_Detected",
            UnrecoverableException => "Unrecoverable_Exception",
            NonIpoptExceptionThrown => "NonIpopt_Exception_Thrown",
            InsufficientMemory => "Insufficient_Memory",
            InternalError => "Internal_Error",
            Unknown(_) => "Unknown",
        }
    }

    /// The status of Ipopt's numeric return code.
    pub(crate) fn from_code(code: i32) -> Self {
        use IpoptStatus::*;
        match code {
            0 => SolveSucceeded,
            1 => SolvedToAcceptableLevel,
            2 => InfeasibleProblemDetected,
            3 => SearchDirectionBecomesTooSmall,
            4 => DivergingIterates,
            5 => UserRequestedStop,
            6 => FeasiblePointFound,
            -1 => MaximumIterationsExceeded,
            -2 => RestorationFailed,
            -3 => ErrorInStepComputation,
            -4 => MaximumCpuTimeExceeded,
            -10 => NotEnoughDegreesOfFreedom,
            -11 => InvalidProblemDefinition,
            -12 => InvalidOption,
            -13 => InvalidNumberDetected,
            -100 => UnrecoverableException,
            -101 => NonIpoptExceptionThrown,
            -102 => InsufficientMemory,
            -199 => InternalError,
            other => Unknown(other),
        }
    }
}

/// The status written to solution files (the file contract's seven values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum Status {
    /// Met Ipopt's own tolerance (`Solve_Succeeded`), and the caller's exact check found every
    /// constraint within tolerance.
    Solved,
    /// Passes the exact check, but the solve ended by another rule (acceptable level, a stall
    /// rule, the iteration cap, a time limit): a usable point, not a converged one.
    Feasible,
    /// Stopped without converging (iteration limit, tiny steps, restoration failure).
    NotConverged,
    /// Ipopt detected local infeasibility.
    Infeasible,
    /// Stopped on request (an observer, Ctrl-C).
    Interrupted,
    /// Stopped by a time limit.
    TimeLimit,
    /// An error: invalid problem, evaluation errors at the start, solver exceptions.
    Failed,
}

impl Status {
    /// The status as written in files (`"solved"`, `"not_converged"`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Solved => "solved",
            Status::Feasible => "feasible",
            Status::NotConverged => "not_converged",
            Status::Infeasible => "infeasible",
            Status::Interrupted => "interrupted",
            Status::TimeLimit => "time_limit",
            Status::Failed => "failed",
        }
    }
}

impl Status {
    /// Whether a point with this status may be used: `solved` or `feasible`.
    pub fn is_usable(self) -> bool {
        matches!(self, Status::Solved | Status::Feasible)
    }

    /// Whether a stop ended the solve: `interrupted` (a request, Ctrl-C) or `time_limit`.
    pub fn is_stop(self) -> bool {
        matches!(self, Status::Interrupted | Status::TimeLimit)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<IpoptStatus> for Status {
    /// Maps Ipopt's codes onto the file statuses *before* any exact check (what Ipopt claims):
    /// `Solve_Succeeded` is `Solved`, `Solved_To_Acceptable_Level` and `Feasible_Point_Found`
    /// are `Feasible`; callers apply [`classify`] with their own check of the constraints.
    /// `User_Requested_Stop` maps to `Interrupted`; a caller whose observer stopped for a time
    /// limit reports `TimeLimit` instead.
    fn from(s: IpoptStatus) -> Self {
        use IpoptStatus::*;
        match s {
            SolveSucceeded => Status::Solved,
            SolvedToAcceptableLevel | FeasiblePointFound => Status::Feasible,
            InfeasibleProblemDetected => Status::Infeasible,
            SearchDirectionBecomesTooSmall
            | DivergingIterates
            | MaximumIterationsExceeded
            | RestorationFailed => Status::NotConverged,
            UserRequestedStop => Status::Interrupted,
            MaximumCpuTimeExceeded => Status::TimeLimit,
            ErrorInStepComputation
            | NotEnoughDegreesOfFreedom
            | InvalidProblemDefinition
            | InvalidOption
            | InvalidNumberDetected
            | UnrecoverableException
            | NonIpoptExceptionThrown
            | InsufficientMemory
            | InternalError
            | Unknown(_) => Status::Failed,
        }
    }
}

/// Which stopping rule ended a solve (the `rule` of a solution's `termination`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum StopRule {
    /// Ipopt met its tolerance `tol` (`Solve_Succeeded`).
    Tolerance,
    /// Ipopt's acceptable-level test (`Solved_To_Acceptable_Level`, `Feasible_Point_Found`).
    AcceptableLevel,
    /// A problem whose cost is constant reached a point that meets every constraint: every
    /// such point is optimal (the KKT conditions hold there with zero multipliers), so it is
    /// converged whatever Ipopt's dual infeasibility (Ipopt ended at its acceptable level).
    FeasiblePoint,
    /// Continuity (Eq. (2.1)) alone determines the whole motion from the fixed start, or shows
    /// that no motion meets it (`crate::contact::determined`); the exact check of that motion
    /// decides, and no solve ran: the only candidate passes it (then it is the optimum,
    /// whatever the cost) or the problem is infeasible.
    Determined,
    /// The plateau rule of [`crate::nlp::stall`]: a window of iterations without progress.
    Plateau,
    /// The no-step rule of [`crate::nlp::stall`]: the line search stopped moving the iterate.
    NoStep,
    /// Ipopt's step became too small (`Search_Direction_Becomes_Too_Small`).
    SmallStep,
    /// The iteration cap (`Maximum_Iterations_Exceeded`).
    IterationLimit,
    /// A time limit (the caller's observer, or `Maximum_CpuTime_Exceeded`).
    TimeLimit,
    /// A stop on request (an observer, Ctrl-C).
    Interrupted,
    /// Ipopt declared the problem locally infeasible.
    LocalInfeasibility,
    /// Ipopt's iterates diverged.
    Diverging,
    /// Ipopt's restoration phase failed.
    RestorationFailed,
    /// Ipopt stopped with an error (invalid numbers, step computation, exceptions, ...).
    SolverError,
    /// No solve ran (no start, a set-up error such as an invalid option or too few degrees of
    /// freedom, a dead worker).
    NotRun,
}

impl StopRule {
    /// The rule Ipopt's own return code stands for.
    pub(crate) fn from_ipopt(s: IpoptStatus) -> Self {
        use IpoptStatus::*;
        match s {
            SolveSucceeded => StopRule::Tolerance,
            SolvedToAcceptableLevel | FeasiblePointFound => StopRule::AcceptableLevel,
            InfeasibleProblemDetected => StopRule::LocalInfeasibility,
            SearchDirectionBecomesTooSmall => StopRule::SmallStep,
            DivergingIterates => StopRule::Diverging,
            UserRequestedStop => StopRule::Interrupted,
            MaximumIterationsExceeded => StopRule::IterationLimit,
            RestorationFailed => StopRule::RestorationFailed,
            MaximumCpuTimeExceeded => StopRule::TimeLimit,
            // Ipopt refused to start: the point written is the caller's start, never an answer.
            NotEnoughDegreesOfFreedom
            | InvalidProblemDefinition
            | InvalidOption
            | InsufficientMemory => StopRule::NotRun,
            ErrorInStepComputation
            | InvalidNumberDetected
            | UnrecoverableException
            | NonIpoptExceptionThrown
            | InternalError
            | Unknown(_) => StopRule::SolverError,
        }
    }
}

/// The status of a point from the rule that ended its solve and whether the point passes the
/// caller's exact check of the constraints (module docs): the library's one termination model.
pub fn classify(rule: StopRule, passes_exact_check: bool) -> Status {
    use StopRule::*;
    match (rule, passes_exact_check) {
        (Interrupted, _) => Status::Interrupted,
        (Tolerance | FeasiblePoint | Determined, true) => Status::Solved,
        (Determined, false) => Status::Infeasible,
        (NotRun, _) => Status::Failed,
        (_, true) => Status::Feasible,
        (TimeLimit, false) => Status::TimeLimit,
        (LocalInfeasibility, false) => Status::Infeasible,
        (SolverError, false) => Status::Failed,
        (
            Tolerance | AcceptableLevel | FeasiblePoint | Plateau | NoStep | SmallStep
            | IterationLimit | Diverging | RestorationFailed,
            false,
        ) => Status::NotConverged,
    }
}

/// How a solve ended: Ipopt's own status and the stopping rule that fired (a stall rule or an
/// observer's time limit may end a solve that Ipopt reports as `User_Requested_Stop`).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Termination {
    /// Ipopt's return status by its own name (`"Solve_Succeeded"`, ...); `null` when Ipopt did
    /// not run.
    pub ipopt: Option<String>,
    /// The stopping rule.
    pub rule: StopRule,
}

impl Termination {
    /// Ipopt ended the solve by its own rule.
    pub fn ipopt(s: IpoptStatus) -> Self {
        Self {
            ipopt: Some(s.name().to_owned()),
            rule: StopRule::from_ipopt(s),
        }
    }

    /// `rule` ended a solve that Ipopt reported as `s`.
    pub fn by(rule: StopRule, s: IpoptStatus) -> Self {
        Self {
            ipopt: Some(s.name().to_owned()),
            rule,
        }
    }

    /// No solve ran.
    pub fn not_run() -> Self {
        Self {
            ipopt: None,
            rule: StopRule::NotRun,
        }
    }

    /// How the solve ended, in words for a reason: `Ipopt ended with NAME (Rule)`, or, when
    /// Ipopt did not run (a stop before its first iteration), `ended before Ipopt ran (Rule)`.
    pub fn in_words(&self) -> String {
        match &self.ipopt {
            Some(name) => format!("Ipopt ended with {name} ({:?})", self.rule),
            None => format!("ended before Ipopt ran ({:?})", self.rule),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_solve_that_never_ran_does_not_say_ipopt_ended() {
        let t = Termination::not_run();
        assert_eq!(t.in_words(), "ended before Ipopt ran (NotRun)");
        let t = Termination::ipopt(IpoptStatus::from_code(0));
        assert_eq!(t.in_words(), "Ipopt ended with Solve_Succeeded (Tolerance)");
    }

    #[test]
    fn every_code_maps() {
        for code in [
            0, 1, 2, 3, 4, 5, 6, -1, -2, -3, -4, -10, -11, -12, -13, -100, -101, -102, -199,
        ] {
            assert!(
                !matches!(IpoptStatus::from_code(code), IpoptStatus::Unknown(_)),
                "{code}"
            );
        }
        assert_eq!(IpoptStatus::from_code(42), IpoptStatus::Unknown(42));
        assert_eq!(Status::from(IpoptStatus::from_code(0)), Status::Solved);
        assert_eq!(Status::from(IpoptStatus::from_code(1)), Status::Feasible);
        assert_eq!(
            IpoptStatus::from_code(-13).name(),
            "Invalid_Number_Detected"
        );
        assert_eq!(Status::from(IpoptStatus::from_code(5)), Status::Interrupted);
        assert_eq!(
            serde_json::to_string(&Status::TimeLimit).unwrap(),
            "\"time_limit\""
        );
    }

    #[test]
    fn solved_needs_the_tolerance_and_the_exact_check() {
        use StopRule::*;
        let rules = [
            Tolerance,
            AcceptableLevel,
            FeasiblePoint,
            Determined,
            Plateau,
            NoStep,
            SmallStep,
            IterationLimit,
            TimeLimit,
            Interrupted,
            LocalInfeasibility,
            Diverging,
            RestorationFailed,
            SolverError,
            NotRun,
        ];
        for rule in rules {
            let (pass, fail) = (classify(rule, true), classify(rule, false));
            assert_eq!(
                pass == Status::Solved,
                matches!(rule, Tolerance | FeasiblePoint | Determined),
                "{rule:?}"
            );
            assert!(!fail.is_usable(), "{rule:?}: {fail}");
            if !matches!(
                rule,
                Tolerance | FeasiblePoint | Determined | Interrupted | NotRun
            ) {
                assert_eq!(pass, Status::Feasible, "{rule:?}");
            }
        }
        assert_eq!(classify(TimeLimit, false), Status::TimeLimit);
        assert_eq!(classify(LocalInfeasibility, false), Status::Infeasible);
        assert_eq!(classify(Determined, false), Status::Infeasible);
        assert_eq!(classify(SolverError, false), Status::Failed);
        assert_eq!(classify(Plateau, false), Status::NotConverged);
        assert_eq!(classify(Interrupted, true), Status::Interrupted);
        assert_eq!(
            serde_json::to_string(&Termination::ipopt(IpoptStatus::SolvedToAcceptableLevel))
                .unwrap(),
            r#"{"ipopt":"Solved_To_Acceptable_Level","rule":"acceptable_level"}"#
        );
    }
}
