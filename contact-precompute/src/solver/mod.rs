//! Normal-contact solvers behind the [`ContactSolver`](crate::problem::ContactSolver) trait.

pub mod qp;

pub use qp::{QpSettings, QpSolver};
