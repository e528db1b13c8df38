//! sim-core: the modal-substructuring vehicle–track simulator of the paper (sections 2–3).
//!
//! Rails are free-free Rayleigh–Timoshenko beams and sleepers free-free Euler–Bernoulli beams
//! on a Winkler foundation, both in modal coordinates; railpads and ballast are interaction
//! forces; the vehicle is a set of rigid bodies on linear suspensions; the wheel–rail contact
//! is Hertzian or tabulated (the `tables` crate).
//!
//! | stage | module |
//! |-------|--------|
//! | beam cross-sections and materials (Table 1) | [`beam`] |
//! | track layout and settings | [`track`] |
//! | rail modes: analytic free-free Timoshenko beam | [`rail_modes`] |
//! | sleeper modes: analytic free-free Euler beam on Winkler foundation | [`sleeper_modes`] |
//! | mode shapes tabulated for evaluation at moving points | [`mode_table`] |
//! | the static flexibility of the rail modes left out | [`residual_flexibility`] |
//! | design quantities: rail and sleeper bending moments, ballast force | [`bending`] |
//! | finite-element beams (the reference model) | [`fe`] |
//! | railpad force laws, eq. (10) | [`railpad`] |
//! | ballast: linear Winkler, tension-less, voided sleepers | [`ballast`] |
//! | the vehicle: rigid bodies on linear suspensions, eq. (7) | [`vehicle`] |
//! | wheel–rail contact: Hertz, eq. (8), or a table, eq. (9) | [`contact`] |
//! | wheel flats, out-of-roundness, corrugation, roughness | [`irregularity`] |
//! | time integration: adaptive Runge–Kutta and fixed-step RK4 | [`integrate`] |
//! | time integration of the modal model: exact linear track, collocated interaction forces | [`exponential`] |
//! | the scenario file (TOML) and the built-in benchmark | [`scenario`] |
//! | the assembled model and its right-hand side, eqs. (1)–(7) | [`model`] |
//! | its dense inner loops, with AVX2 + FMA versions chosen at run time | [`kernels`] |
//! | a run: static equilibrium, integration, history.csv, summary.json | [`simulate`] |
//! | plots of a run | [`plots`] |
//! | the energy balance of a run (a test invariant) | [`energy`] |
//! | track receptance (FRF) by modal substructuring, eqs. (11)–(17) | [`receptance`] |
//! | modal truncation: criterion (18), rail modes needed (Fig. 12) | [`truncation`] |
//! | the `railmodal` command line | [`cli`] |
//!
//! Conventions (SPEC §3): x along the rail in the direction of travel, y transverse, z up; SI
//! units inside.

// Unsafe code only in `kernels` (the AVX2 kernels behind a CPU check), each block with its
// SAFETY comment.
#![deny(unsafe_code)]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]
// `!(x > 0.0)` is the idiom that also rejects NaN in input checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod ballast;
pub mod beam;
pub mod bending;
pub mod cli;
pub mod contact;
pub mod energy;
pub mod error;
pub mod exponential;
pub mod fe;
pub mod impacts;
pub mod integrate;
pub mod irregularity;
#[allow(unsafe_code)]
pub mod kernels;
pub mod mode_table;
pub mod model;
pub mod plots;
pub mod quadrature;
pub mod rail_modes;
pub mod railpad;
pub mod receptance;
pub mod residual_flexibility;
pub mod scenario;
pub mod simulate;
pub mod sleeper_modes;
pub mod track;
pub mod truncation;
pub mod vehicle;

pub use error::SimError;
