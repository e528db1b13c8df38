//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong in contact-precompute. Messages say what was wrong and what
/// to do about it; the CLI prints them and exits with status 1.
#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    /// A user input (flag, config key, file content) is outside its allowed range.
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

    /// The QP or CG solver did not reach a solution.
    /// What to change is the front end's advice ([`crate::hints`]).
    #[error(
        "{solver} solver stopped with status {failure} at angle {angle_deg:.4} deg, load {load_n} N \
         ({cells} cells)"
    )]
    SolverFailed {
        /// Solver name.
        solver: &'static str,
        /// The status the solver reported.
        failure: SolveFailure,
        /// Case angle (deg).
        angle_deg: f64,
        /// Case load (N).
        load_n: f64,
        /// Cells of the failing solve.
        cells: usize,
    },

    /// A case's mesh has more cells than the solver's `max_cells` allows: refused before it
    /// is allocated. (The coarser mesh to use is the front end's advice, [`crate::hints`].)
    #[error(
        "the mesh at angle {angle_deg:.4} deg, load {load_n} N would have {cells} cells \
         ({dx:.3e} x {dy:.3e} m), more than [solver.{solver}] max_cells = {limit} allows \
         ({solver}.max_cells bounds the memory a case needs: about 200 bytes a cell for cg, \
         16 n^2 bytes for qp)"
    )]
    GridTooLarge {
        /// Solver name.
        solver: &'static str,
        /// The grid's cell count (or `NX x NY` when the product overflows).
        cells: String,
        /// Cell size along x (m).
        dx: f64,
        /// Cell size along y (m).
        dy: f64,
        /// The solver's limit.
        limit: usize,
        /// Case angle (deg).
        angle_deg: f64,
        /// Case load (N).
        load_n: f64,
    },

    /// The adaptive potential-contact box did not settle. (Which geometry inputs to check is
    /// the front end's advice, [`crate::hints`].)
    #[error(
        "the contact patch at angle {angle_deg:.4} deg, load {load_n} N still touched the \
         potential contact box after {attempts} enlargements ({cells} cells); the geometry may \
         not be non-conformal there"
    )]
    BoxDidNotSettle {
        /// Case angle (deg).
        angle_deg: f64,
        /// Case load (N).
        load_n: f64,
        /// Enlargements tried.
        attempts: usize,
        /// Cells of the last box.
        cells: usize,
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
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },

    /// A TOML configuration file is malformed or has unknown keys.
    #[error("config file {path}: {message}")]
    Config {
        /// The file.
        path: PathBuf,
        /// What the TOML parser said.
        message: String,
    },

    /// The sweep checkpoint does not belong to this sweep.
    #[error("checkpoint {path} was written by a different sweep ({detail}); delete it or run without --resume")]
    CheckpointMismatch {
        /// The checkpoint file.
        path: PathBuf,
        /// What differs.
        detail: String,
    },

    /// The sweep was interrupted (Ctrl-C, or `stop_after`); finished cases are kept.
    #[error(
        "sweep interrupted after {done} of {total} cases; the finished ones are kept in {checkpoint}: \
         rerun the same command with --resume to finish"
    )]
    Interrupted {
        /// Cases finished so far (including resumed ones).
        done: usize,
        /// Cases in the sweep.
        total: usize,
        /// The checkpoint file.
        checkpoint: PathBuf,
    },

    /// A record of a checkpoint or part file has a valid checksum but values outside their
    /// physical range: the file is damaged.
    #[error(
        "{path} is damaged: {detail}; delete it and compute its cases again (for a part file: \
         rerun its shard)"
    )]
    DamagedRecord {
        /// The checkpoint or part file.
        path: PathBuf,
        /// Which record and what is wrong.
        detail: String,
    },

    /// A case failed in a way that resuming would repeat, so the sweep's checkpoint, which
    /// could never finish, was removed.
    #[error(
        "{error}\n(the sweep cannot finish with these settings, so its checkpoint {} was \
         removed; change the settings the message names and run it again)",
        checkpoint.display()
    )]
    Abandoned {
        /// What failed.
        error: Box<ContactError>,
        /// The checkpoint that was removed.
        checkpoint: PathBuf,
    },

    /// The part files given to `merge` are not all the shards of one finished sweep.
    #[error("cannot merge: {detail}")]
    Merge {
        /// Which file is wrong and how, and what to do.
        detail: String,
    },

    /// A table could not be read, written or exported.
    #[error(transparent)]
    Table(#[from] tables::TableError),
}

impl ContactError {
    /// Shorthand for [`ContactError::Invalid`].
    pub fn invalid(what: impl Into<String>, detail: impl Into<String>) -> Self {
        ContactError::Invalid {
            what: what.into(),
            detail: detail.into(),
        }
    }

    /// Whether this is a failure to write stdout because its reader has gone (EPIPE, as
    /// after `| head -1`): not an error of the user's, nothing to report.
    pub fn is_broken_stdout(&self) -> bool {
        matches!(
            self,
            ContactError::Io { path, source, .. }
                if source.kind() == std::io::ErrorKind::BrokenPipe && path.as_os_str() == "stdout"
        )
    }

    /// Shorthand for [`ContactError::Io`].
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ContactError::Io {
            action,
            path: path.into(),
            source,
        }
    }
}

/// Why a solver gave up: a status, as clarabel's `SolverStatus` (the advice of what to change
/// is the front end's, [`crate::hints`], not the solver's).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SolveFailure {
    /// The iteration limit was reached.
    #[error("MaxIterations ({limit})")]
    MaxIterations {
        /// The solver's `max_iter`.
        limit: u32,
    },
    /// The iteration produced non-finite forces.
    #[error("NumericalError (non-finite forces)")]
    NonFinite,
    /// clarabel stopped short of `Solved` with this status (`AlmostSolved`,
    /// `InsufficientProgress`, `NumericalError`, ...).
    #[error("{0:?}")]
    Qp(clarabel::solver::SolverStatus),
    /// clarabel refused the problem before solving it.
    #[error("setup error: {0}")]
    QpSetup(String),
    /// The grid is larger than the dense solve's `max_cells`.
    #[error("grid of {cells} cells refused: the dense clarabel solve takes at most qp.max_cells = {limit}")]
    GridTooLarge {
        /// Cells of the grid.
        cells: usize,
        /// The solver's `max_cells`.
        limit: usize,
    },
}
