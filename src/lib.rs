//! effopt: co-design of the shape and the motion of planar robot effectors by nonlinear
//! programming, after the thesis *Effector Shape and Motion Optimization* (R. H. Jiang, MIT).
#![warn(missing_docs)]
pub mod contact;
pub mod geometry;
pub mod grasp;
pub mod io;
pub mod nlp;
pub mod render;
pub mod stats;
