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
}

impl SimError {
    /// An [`SimError::Invalid`] for `what` with the given detail.
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        SimError::Invalid {
            what: what.into(),
            detail: detail.into(),
        }
    }
}
