//! Parallel-jaw gripper design for sets of objects, thesis Chapter 3.

pub mod config;
pub mod problem;
pub mod qp;
pub mod quality;
pub mod cost;
pub mod multistart;
pub mod nlp;
pub mod solution;

pub use multistart::{RunOutcome, ShardSpec, StartSettings};
pub use nlp::{GraspNlp, GraspSettings};
pub use solution::GraspSolution;
