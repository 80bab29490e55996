//! Parallel-jaw gripper design for sets of objects, thesis Chapter 3.

pub mod auto;
pub mod config;
pub mod cost;
pub mod design;
pub mod jaws;
pub mod multistart;
pub mod nlp;
pub mod problem;
pub mod qp;
pub mod quality;
pub mod recheck;
pub mod robustness;
pub mod scale;
pub mod solution;
pub(crate) mod validate;
pub mod verify;

pub use design::{design, DesignSettings, GraspDesign, GraspError};
pub use multistart::{RunOutcome, ShardOutcomes, ShardSpec, StartSettings};
pub use nlp::{GraspNlp, GraspSettings};
pub use problem::GraspProblem;
pub use robustness::robustness;
pub use solution::GraspSolution;
