//! railmodal's shared scalar numerics, one home for what the contact geometry, the contact
//! tables and the track's modes all need: Brent's root finding and golden-section
//! maximisation ([`roots`]), and the wrap of angles on the wheel ([`angle`]); and how a
//! caller watches and stops the long runs built on them, a simulation or a contact sweep
//! ([`control`]: a progress observer and a cancellation token).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod angle;
pub mod control;
pub mod roots;

pub use angle::{wrap_pi, wrap_pi_by_reflection};
pub use control::{CancellationToken, Observer, Progress, ProgressTally};
pub use roots::{brent_root, golden_max};
