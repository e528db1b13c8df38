//! contact-precompute: Kalker-style normal contact of wheels with flats on a rail.

pub mod case;
pub mod elliptic;
pub mod error;
pub mod geometry;
pub mod hertz;
pub mod influence;
pub mod mesh;
pub mod numeric;
pub mod problem;
pub mod solver;
pub mod wheel;

pub use error::ContactError;
