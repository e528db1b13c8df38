//! The `railmodal` binary: see [`sim_core::cli`].

fn main() {
    let _ = ctrlc::set_handler(|| {
        sim_core::simulate::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let mut out = std::io::stdout();
    if let Err(e) = sim_core::cli::run(std::env::args_os(), &mut out) {
        eprintln!("railmodal: {e}");
        std::process::exit(1);
    }
}
