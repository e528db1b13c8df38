//! contact-precompute: Kalker-style normal contact of wheels with flats on a rail, swept over
//! wheel angle x load and fitted into railmodal contact tables.
//!
//! The pipeline reads top to bottom, one module per stage:
//!
//! | stage | module |
//! |-------|--------|
//! | tread shape r(psi): round, fresh flat, rounded flat, profile | [`wheel`] |
//! | rigid first touch, rigid drop eta(alpha), undeformed gap h(x, y) | [`geometry`] |
//! | closed-form Hertz (the reference) | [`hertz`], [`elliptic`] |
//! | cells and the mesh rule | [`mesh`] |
//! | Love's influence coefficients of the half-space | [`influence`] |
//! | the influence operator by zero-padded FFT | [`convolution`] |
//! | the contact problem and the solver trait | [`problem`] |
//! | the solvers: clarabel QP and bound-constrained CG | [`solver`] |
//! | one case: adaptive box, mesh, solve, results | [`case`] |
//! | the pressure field: CSV, colour map, equivalent semi-axes | [`patch`] |
//! | the angle x load sweep, checkpoint, table assembly | [`sweep`] |
//! | sharded sweeps for clusters: part files and `merge` | [`shard`] |
//! | one writer per output file | [`lock`] |
//! | the fit F = k delta_e^gamma | [`fit`] |
//! | report and plots against Hertz (plots by `railmodal-plot`) | [`report`] |
//! | inputs, presets, TOML | [`config`] |
//! | the front ends' advice on a failed case (flags, keyword arguments) | [`hints`] |
//! | command line (with the feature `plots`, on by default, as are the plots) | [`cli`] |
//!
//! Conventions: x along the rail in the direction of travel, y transverse, z up; SI
//! units inside; alpha = 0 with the flat's centre at the bottom, alpha > 0 once it has passed.

#![forbid(unsafe_code)]
#![warn(missing_docs)]
// `!(x > 0.0)` is the idiom that also rejects NaN in input checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod case;
#[cfg(feature = "plots")]
pub mod cli;
pub mod config;
pub mod convolution;
pub mod elliptic;
pub mod error;
pub mod fit;
pub mod geometry;
pub mod hertz;
pub mod hints;
pub mod influence;
pub mod lock;
pub mod mesh;
pub mod patch;
pub mod problem;
pub mod progress;
pub mod report;
pub mod shard;
pub mod shard_spec;
pub mod solver;
pub mod sweep;
pub mod wheel;

pub use error::ContactError;
