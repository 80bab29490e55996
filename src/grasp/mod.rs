//! Parallel-jaw gripper design for sets of objects, thesis Chapter 3.

pub mod config;
pub mod problem;
pub mod qp;
pub mod quality;
