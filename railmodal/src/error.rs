//! The crate's error type: what was wrong and how to fix it.

use std::path::PathBuf;

use contact_precompute::ContactError;
use sim_core::SimError;
use tables::TableError;

/// An error of the `railmodal` program; every one is a user error (exit status 1).
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A simulator command, or a run's scenario, failed.
    #[error(transparent)]
    Sim(#[from] SimError),

    /// The contact solver refused or failed (a table built on demand).
    #[error(transparent)]
    Contact(#[from] ContactError),

    /// A checkpoint or table file could not be read or written.
    #[error(transparent)]
    Table(#[from] TableError),

    /// A study file could not be parsed (unknown key, wrong type); the message names the key
    /// and the line.
    #[error("study {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },

    /// A value of the study file is outside its allowed range.
    #[error("study {path}: invalid {key}: {detail}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The key, e.g. `grid.speed_kmh[2]`.
        key: String,
        /// What was given and what is allowed.
        detail: String,
    },

    /// A file or folder could not be read or written.
    #[error("{what} {}: {source}", path.display())]
    Io {
        /// What was being done ("reading", "creating", ...).
        what: &'static str,
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },

    /// `--resume` on another study's checkpoint, or parts that do not make one study.
    #[error("{0}")]
    Mismatch(String),

    /// Stopped by Ctrl-C, SIGTERM or SIGHUP: the finished runs are in the checkpoint.
    #[error(
        "interrupted after {done} of {total} runs; the finished runs are kept in {}: run the \
         same command with --resume to do the rest",
        checkpoint.display()
    )]
    Interrupted {
        /// Runs finished (this shard's).
        done: usize,
        /// Runs of the study (this shard's).
        total: usize,
        /// The checkpoint.
        checkpoint: PathBuf,
    },
}

impl StudyError {
    /// An [`StudyError::Io`] error.
    pub fn io(what: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        StudyError::Io {
            what,
            path: path.into(),
            source,
        }
    }
}
