//! The crate's one error type.

/// Everything that can go wrong in sim-core. Messages say what was wrong and what to do about
/// it; the CLI prints them and exits with status 1.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A user input (flag, scenario key, file content) is outside its allowed range.
    #[error("invalid {what}: {detail}")]
    Invalid {
        /// The flag, key or quantity at fault.
        what: String,
        /// What was given and what is allowed.
        detail: String,
    },

    /// The command line could not be parsed (clap's message, with the usage line).
    #[error("{0}")]
    Usage(String),

    /// A scenario file could not be parsed (unknown key, wrong type); the message names the
    /// key and the line.
    #[error("scenario {path}: {message}")]
    Scenario {
        /// The file.
        path: std::path::PathBuf,
        /// The parser's message.
        message: String,
    },

    /// The time integration failed; what was computed up to then is in `out`.
    #[error("{message}\n(the history and summary up to the failure are in {})", out.display())]
    Diverged {
        /// The integrator's message, with the time and the likely cause.
        message: String,
        /// The output directory.
        out: std::path::PathBuf,
    },

    /// The run was stopped by Ctrl-C, SIGTERM or SIGHUP; what was computed up to then is in
    /// `out` (summary.json says `"status": "interrupted"`).
    #[error(
        "interrupted at t = {simulated_s:.4} s: the history and summary up to there are in {} \
         (summary.json \"status\": \"interrupted\"); rerun the command for the whole run",
        out.display()
    )]
    Interrupted {
        /// Simulated time reached (s).
        simulated_s: f64,
        /// The output directory.
        out: std::path::PathBuf,
    },

    /// A plot could not be written.
    #[cfg(feature = "plots")]
    #[error(transparent)]
    Plot(#[from] railmodal_plot::PlotError),

    /// Reading or writing a file failed.
    #[error("{action} {path}: {source}")]
    Io {
        /// What was being done ("reading", "writing", ...).
        action: &'static str,
        /// The file.
        path: std::path::PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

impl SimError {
    /// An [`SimError::Io`] for `path`.
    pub fn io(
        action: &'static str,
        path: impl Into<std::path::PathBuf>,
        source: std::io::Error,
    ) -> Self {
        SimError::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// An [`SimError::Invalid`] for `what` with the given detail.
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        SimError::Invalid {
            what: what.into(),
            detail: detail.into(),
        }
    }
}
