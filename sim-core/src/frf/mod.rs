//! Track receptance (FRF) and modal truncation: the paper's section 4.2–4.3.
//!
//! - [`receptance`]: the receptance by modal substructuring, eqs. (11)–(17);
//! - [`truncation`]: criterion (18) and the rail modes a model needs (Fig. 12).
//!
//! The FE reference receptance is [`crate::fe::harmonic`].

pub mod receptance;
pub mod truncation;
