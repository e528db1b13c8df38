//! The `railmodal` binary: see [`railmodal::cli`].

fn main() -> std::process::ExitCode {
    railmodal::cli::main()
}
