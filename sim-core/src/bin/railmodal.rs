//! The `railmodal` binary: see [`sim_core::cli`].

fn main() -> std::process::ExitCode {
    sim_core::cli::main()
}
