//! effopt: co-design of the shape and the motion of planar robot effectors by nonlinear
//! programming, after the thesis *Effector Shape and Motion Optimization* (R. H. Jiang, MIT).
//!
//! # Entry points
//! - Contact-trajectory design (Chapter 2): build a [`ContactProblem`] (or read one with
//!   [`load_problem`]) and call [`contact::solve`]; check the result with
//!   [`contact::verify::verify`].
//! - Gripper design (Chapter 3): build a [`GraspProblem`] (or read one) and call
//!   [`grasp::design()`] with [`DesignSettings`] and an executor ([`grasp::design::Sequential`]
//!   runs in this process).
//! - Both refuse a problem that fails [`ContactProblem::validate`] /
//!   [`GraspProblem::validate`] with a [`ProblemError`], the file loader's own message.
//!
//! The types most programs need are re-exported here, with the math types of the API
//! ([`Point2`], [`Vector2`], and [`nalgebra`] itself). The modules hold the rest.
//!
//! # Features
//! `cli` (default): the `effopt` binary. A program that embeds the library depends on effopt
//! with `default-features = false` and compiles none of the command line's crates.
#![warn(missing_docs)]
pub mod contact;
pub mod geometry;
pub mod grasp;
pub mod io;
pub mod nlp;
pub mod problem;
pub mod render;
pub mod stats;

pub use nalgebra;
pub use nalgebra::{Point2, Vector2};

pub use contact::{ContactError, ContactProblem, ContactSolution, SolveOptions};
pub use geometry::{Polygon, PolygonError, Pose};
pub use grasp::{DesignSettings, GraspDesign, GraspError, GraspProblem, GraspSolution};
pub use io::{load_problem, LoadError, Problem};
pub use nlp::{Observer, Status};
pub use problem::ProblemError;
