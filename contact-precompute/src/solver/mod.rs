//! Normal-contact solvers behind the [`ContactSolver`](crate::problem::ContactSolver) trait:
//! [`QpSolver`] (clarabel, the exact reference) and [`CgSolver`] (matrix-free, fast).

pub mod cg;
pub mod qp;

pub use cg::{CgSettings, CgSolver};
pub use qp::{QpSettings, QpSolver};
