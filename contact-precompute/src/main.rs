//! The `contact-precompute` binary: see [`contact_precompute::cli`].

fn main() -> std::process::ExitCode {
    contact_precompute::cli::main()
}
