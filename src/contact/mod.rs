//! Contact-trajectory effector design, thesis Chapter 2.

pub mod problem;

pub use problem::{
    Contact, ContactProblem, CostKind, CostTerm, DofSet, EffectorSpec, Parameterization,
    SolverSpec, Step,
};
