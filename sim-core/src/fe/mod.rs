//! Finite-element beams: the reference model against which the modal (analytic) model is
//! validated (SPEC §6–7), and the building blocks of the FE track model.
//!
//! - [`element`]: two-node element matrices — the interdependent-interpolation Timoshenko element
//!   (Friedman & Kosmatka 1993; consistent mass with rotary inertia) and the Euler–Bernoulli
//!   Hermite element with a consistent Winkler foundation (Przemieniecki 1968);
//! - [`band`]: symmetric banded storage and its LDLᵀ factorisation (real, and complex for
//!   harmonic analysis);
//! - [`beam`]: assembly of uniform free-free beams;
//! - [`eigen`]: lowest eigenvalues by Sturm-sequence bisection, eigenvectors by inverse iteration,
//!   a dense cross-check;
//! - [`quadrature`]: Gauss–Legendre rules;
//! - [`track`]: the FE reference model of the whole track (both rails, sleepers, pads, ballast);
//! - [`dynamic`]: that track with the vehicle and the wheel–rail contact in the time domain
//!   (HHT-α, the effective matrix factored once; `railmodal simulate --model fe`).
//! - [`harmonic`]: its harmonic response, the FE reference receptance.

pub mod band;
pub mod beam;
pub mod dynamic;
pub mod eigen;
pub mod element;
pub mod harmonic;
/// The crate's Gauss–Legendre rule (shared with the modal track; it lives in
/// [`crate::quadrature`]).
pub use crate::quadrature;
pub mod track;

pub use band::{BandLdlt, ComplexSymBand, SymBandMatrix};
pub use beam::{euler_winkler_beam, timoshenko_beam, BeamFe};
pub use eigen::{count_below, dense_eigenvalues, eigenvector, lowest_eigenvalues};
