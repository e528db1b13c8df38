//! Finite-element beams: the reference model against which the modal (analytic) model is
//! validated (SPEC §6–7), and the building blocks of the FE track model.
//!
//! - [`element`]: two-node element matrices — the interdependent-interpolation Timoshenko element
//!   (Friedman & Kosmatka 1993; consistent mass with rotary inertia) and the Euler–Bernoulli
//!   Hermite element with a consistent Winkler foundation (Przemieniecki 1968);
//! - [`beam`]: assembly of uniform free-free beams;
//! - [`eigen`]: lowest eigenvalues by Sturm-sequence bisection, eigenvectors by inverse iteration,
//!   a dense cross-check;
//! - [`track`]: the FE reference model of the whole track (both rails, sleepers, pads, ballast);
//! - [`dynamic`]: that track with the vehicle and the wheel–rail contact in the time domain
//!   (HHT-α, the effective matrix factored once; `railmodal simulate --model fe`);
//! - [`harmonic`]: its harmonic response, the FE reference receptance.
//!
//! The banded storage and LDLᵀ factorisation and the Gauss–Legendre rules the FE code uses are
//! shared with the modal track and live in [`crate::numeric`]. The FE reference reads the
//! scenario and reports its forces in the vocabulary of [`crate::run`], as the modal model
//! ([`crate::model`]) does; a track component added to the modal model must be added here
//! too ([`track`], [`dynamic`]).

pub mod beam;
pub mod dynamic;
pub mod eigen;
pub mod element;
pub mod harmonic;
pub mod track;

pub use beam::{euler_winkler_beam, timoshenko_beam, BeamFe};
pub use eigen::{count_below, dense_eigenvalues, eigenvector, lowest_eigenvalues};
