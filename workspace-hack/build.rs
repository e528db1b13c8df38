//! Empty: a build script makes cargo resolve the `[build-dependencies]` of Cargo.toml, whose
//! features are the point of this crate.
fn main() {}
