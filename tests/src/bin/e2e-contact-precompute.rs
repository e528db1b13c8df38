//! The `contact-precompute` program, built inside this package so that its end-to-end tests
//! (the bad-input catalogue, the kill/resume test) run the current code through
//! `CARGO_BIN_EXE_e2e-contact-precompute`: the real binary's `main` is this same call.

fn main() -> std::process::ExitCode {
    contact_precompute::cli::main()
}
