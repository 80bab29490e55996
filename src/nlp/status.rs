//! Solve statuses: Ipopt's own return codes, and the six statuses of effopt's solution files.

use serde::{Deserialize, Serialize};

/// Every return code of Ipopt 3.11's `ApplicationReturnStatus`, plus `Unknown` for a code
/// outside the enum (the bindings use a newtype, so such a code is not undefined behaviour).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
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
    /// The status of Ipopt's numeric return code.
    pub fn from_code(code: i32) -> Self {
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

/// The status written to solution files (the file contract's six values).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Converged, and the caller found every constraint within tolerance.
    Solved,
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
            Status::NotConverged => "not_converged",
            Status::Infeasible => "infeasible",
            Status::Interrupted => "interrupted",
            Status::TimeLimit => "time_limit",
            Status::Failed => "failed",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl From<IpoptStatus> for Status {
    /// Maps Ipopt's codes onto the file statuses. `Solved_To_Acceptable_Level` and
    /// `Feasible_Point_Found` map to `Solved`; callers downgrade it when their own check of the
    /// constraints fails. `User_Requested_Stop` maps to `Interrupted`; a caller whose observer
    /// stopped for a time limit reports `TimeLimit` instead.
    fn from(s: IpoptStatus) -> Self {
        use IpoptStatus::*;
        match s {
            SolveSucceeded | SolvedToAcceptableLevel | FeasiblePointFound => Status::Solved,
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

#[cfg(test)]
mod tests {
    use super::*;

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
        assert_eq!(Status::from(IpoptStatus::from_code(5)), Status::Interrupted);
        assert_eq!(
            serde_json::to_string(&Status::TimeLimit).unwrap(),
            "\"time_limit\""
        );
    }
}
