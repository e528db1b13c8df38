//! railmodal's shared scalar numerics, one home for what the contact geometry, the contact
//! tables and the track's modes all need: Brent's root finding and golden-section
//! maximisation ([`roots`]), and the wrap of angles on the wheel ([`angle`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod angle;
pub mod roots;

pub use angle::wrap_pi;
pub use roots::{brent_root, golden_max};
