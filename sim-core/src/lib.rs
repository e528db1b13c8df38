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
//! | rail modes: analytic free-free Timoshenko beam | [`rail_modes`] |
//! | sleeper modes: analytic free-free Euler beam on Winkler foundation | [`sleeper_modes`] |
//! | mode shapes tabulated for evaluation at moving points | [`mode_table`] |
//! | finite-element beams (the reference model) | [`fe`] |
//! | railpad force laws, eq. (10) | [`railpad`] |
//! | ballast: linear Winkler, tension-less, voided sleepers | [`ballast`] |
//! | the vehicle: rigid bodies on linear suspensions, eq. (7) | [`vehicle`] |
//! | wheel flats, out-of-roundness, corrugation, roughness | [`irregularity`] |
//! | time integration: adaptive Runge–Kutta and fixed-step RK4 | [`integrate`] |
//!
//! Conventions (SPEC §3): x along the rail in the direction of travel, y transverse, z up; SI
//! units inside.

#![warn(missing_docs)]
// `!(x > 0.0)` is the idiom that also rejects NaN in input checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod ballast;
pub mod beam;
pub mod error;
pub mod fe;
pub mod integrate;
pub mod irregularity;
pub mod mode_table;
pub mod rail_modes;
pub mod railpad;
pub mod sleeper_modes;
pub mod vehicle;

pub use error::SimError;
