//! The `railmodal` program, built inside this package for its end-to-end tests (see
//! `e2e-contact-precompute`): the real binary's `main` is this same call.

fn main() -> std::process::ExitCode {
    railmodal::cli::main()
}
