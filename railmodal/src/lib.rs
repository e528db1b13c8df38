//! The `railmodal` program (SPEC §10): the simulator's commands (`simulate`, `frf`,
//! `modes-needed`, `scenario`, from [`sim_core::io::cli`]) and impact studies ([`study`]): grids of
//! wheel-flat simulations over speed, flat, strike position, wheel, vehicle and contact law,
//! run in parallel, checkpointed, sharded, with the contact tables they need built on demand
//! by [`contact_precompute`].
//!
//! The layering: `sim-core` (the simulator) and `contact-precompute` (the contact solver)
//! know nothing of each other; this crate is where they meet.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cli;
pub mod error;
pub mod study;

pub use error::StudyError;
