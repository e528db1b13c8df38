//! Shared numerics: the linear algebra, quadrature and dense inner loops that the modal model
//! and the FE reference both use. Nothing here knows about rails or wheels, so the modal track
//! never imports the FE reference's code (and the FE reference not the modal model's) to
//! factor, integrate or multiply.
//!
//! - [`band`]: symmetric banded storage and its LDLᵀ factorisation (real, and complex symmetric
//!   for harmonic analysis);
//! - [`quadrature`]: Gauss–Legendre rules;
//! - [`gmres`]: GMRES with right preconditioning (the static equilibrium's Newton steps);
//! - [`kernels`]: the dense inner loops of the right-hand sides and integrators, with AVX2 + FMA
//!   versions chosen at run time (the crate's only unsafe code).
//!
//! A new numerical method that more than one physics module needs goes here; one that a single
//! module needs stays in that module.

pub mod band;
pub mod gmres;
// The AVX2 kernels behind a CPU check, each block with its SAFETY comment.
#[allow(unsafe_code)]
pub mod kernels;
pub mod quadrature;
