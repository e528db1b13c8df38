//! sim-core: the modal-substructuring vehicle–track simulator of the paper (sections 2–3).
//!
//! Rails are free-free Rayleigh–Timoshenko beams and sleepers free-free Euler–Bernoulli beams
//! on a Winkler foundation, both in modal coordinates; railpads and ballast are interaction
//! forces; the vehicle is a set of rigid bodies on linear suspensions; the wheel–rail contact
//! is Hertzian or tabulated (the `tables` crate).
//!
//! The modules, bottom to top (each depends only on those above it; `scripts/module_cycles.py`
//! checks it):
//!
//! - [`numeric`]: shared numerics: banded LDLᵀ, Gauss–Legendre rules, the dense inner loops
//!   (AVX2 + FMA versions chosen at run time);
//! - [`track`]: the track's layout and settings, rail and sleeper modes, mode tables, railpads
//!   (eq. (10)), ballast and the design quantities (bending moments, ballast force);
//! - [`vehicle`]: rigid bodies on linear suspensions, eq. (7);
//! - [`contact`]: wheel–rail contact, Hertz (eq. (8)) or a table (eq. (9)), and the wheel and
//!   rail irregularities;
//! - [`integrate`]: time integration: adaptive Runge–Kutta, fixed-step RK4, the collocation
//!   numerics, the HHT-α scheme;
//! - [`run`]: what the modal and the FE model share: the scenario file, where the wheels are,
//!   the forces a model reports, the impacts;
//! - [`model`]: the modal model, eqs. (1)–(7): assembly, right-hand side, static correction,
//!   its exponential integrator, the energy balance;
//! - [`frf`]: track receptance by modal substructuring, eqs. (11)–(17), and modal truncation,
//!   criterion (18);
//! - [`fe`]: finite-element beams and the FE reference model (static, harmonic, time domain);
//! - [`io`]: a run end to end: the `railmodal` commands, the run, `history.csv` and
//!   `summary.json`, plots.
//!
//! Where a new piece goes (each module's docs say more; `docs/design.md` has the whole list):
//!
//! - a contact law: a variant of [`contact::WheelRailContact`], named by a variant of
//!   [`contact::ContactModel`] (the `contact.model` key, `--contact`), with methods that say
//!   what the models need of it ([`contact::WheelRailContact::contact_point_shift`], ...);
//! - an irregularity: [`contact::irregularity`], its settings in `IrregularitySettings` and its
//!   evaluation in `Irregularities`;
//! - an integrator: a variant of [`integrate::Method`] with its own settings struct in
//!   [`integrate::SolverSettings`] (like [`integrate::Tsit5Settings`]), in [`integrate`], or next
//!   to the model it exploits (like [`model::exponential`]);
//! - a track component (a pad or ballast law, a support): its own module in [`track`], its
//!   settings in [`track::TrackSettings`]; both the modal model and the FE reference assemble it;
//! - a choice among named values in a settings table: an enum with serde names, which also
//!   derives [`clap::ValueEnum`] when a flag sets it (the flag then parses it, [`io::cli`]).
//!
//! Conventions (SPEC §3): x along the rail in the direction of travel, y transverse, z up; SI
//! units inside.

// Unsafe code only in `numeric::kernels` (the AVX2 kernels behind a CPU check), each block
// with its SAFETY comment.
#![deny(unsafe_code)]
#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]
// `!(x > 0.0)` is the idiom that also rejects NaN in input checks.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod contact;
pub mod error;
pub mod fe;
pub mod frf;
pub mod integrate;
pub mod io;
pub mod model;
pub mod numeric;
pub mod run;
pub mod track;
pub mod vehicle;

pub use error::SimError;
