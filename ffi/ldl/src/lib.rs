//! `libhsl.so` for Ipopt's HSL loader: MA27's Fortran interface (`ma27id_`, `ma27ad_`,
//! `ma27bd_`, `ma27cd_`) over a Bunch–Kaufman LDLᵀ written in Rust.
//!
//! Debian's Ipopt 3.11 is built with the run-time HSL loader: with `linear_solver = ma27` it
//! opens `libhsl.so` and looks up these four symbols. It also looks up MA57, MA77, MA86, MA97,
//! MC19 and MC68 entry points; a missing one only makes that routine unavailable, so this
//! library defines none of them. Ipopt then must not be asked for `linear_system_scaling =
//! mc19`, its default with MA27: effopt sets `linear_system_scaling = none`.
//!
//! - [`dense`]: the factorization and solve on a packed lower triangle;
//! - [`sparse`]: a multifrontal factorization with delayed pivots for larger systems;
//! - [`counters`]: process-wide counts of the factorizations, for measurements;
//! - [`ma27`]: the four entry points, their arguments and error codes, and the choice of path
//!   by size;
//! - [`stop`]: a hook the caller sets to interrupt a factorization.

pub mod counters;
pub mod dense;
pub mod ma27;
pub mod sparse;
pub mod stop;

pub use ma27::{ma27ad_, ma27bd_, ma27cd_, ma27id_, Int};
