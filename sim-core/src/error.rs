//! The crate's one error type, [`SimError`]: input errors ([`SimError::Invalid`]) apart from
//! numerical failures ([`SimError::Numerical`], with the kind of failure as a
//! [`NumericalFailure`], as clarabel's `SolverStatus` names how a solve ended) and from the
//! time integrator's typed error ([`SimError::Integration`]).
//!
//! Messages say what went wrong in the library's terms; the advice that names a flag or a
//! scenario key (`--rail-modes`, `solver.method = "tsit5"`) for a numerical or integration
//! failure is added where the error is reported, by [`crate::io::hints`], keyed by the kind.

use std::fmt;

use crate::integrate::IntegrationError;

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

    /// The scenario asks for something the FE reference model does not represent (the modal
    /// model does): the key at fault and what the FE model has instead. The front end
    /// ([`crate::io::hints`]) points to the modal model.
    #[error("invalid {what}: {detail}")]
    NotInFeModel {
        /// The scenario key at fault.
        what: String,
        /// What was given and what the FE model has.
        detail: String,
    },

    /// A numerical method failed on inputs that passed validation: an iteration that did not
    /// converge, a singular or indefinite matrix, a non-finite value. The message says what
    /// to check.
    #[error("{stage} failed: {detail}")]
    Numerical {
        /// The computation that failed.
        stage: Stage,
        /// How it failed.
        failure: NumericalFailure,
        /// What happened, in words, and what in the model to check.
        detail: String,
    },

    /// The time integrator failed (or cannot integrate this model), with its typed error.
    #[error("{0}")]
    Integration(#[source] Box<IntegrationError>),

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
        /// Why: the modal integrator's [`SimError::Integration`] or the FE stepper's
        /// [`SimError::Numerical`] (with the time and the likely cause).
        #[source]
        source: Box<SimError>,
        /// `source` as the front end reports it, with the advice for its kind of failure
        /// ([`crate::io::hints::render`]); also `summary.json`'s `message`.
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

    /// A [`SimError::Numerical`] failure of `stage`.
    pub fn numerical(stage: Stage, failure: NumericalFailure, detail: impl Into<String>) -> Self {
        SimError::Numerical {
            stage,
            failure,
            detail: detail.into(),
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

impl From<Box<IntegrationError>> for SimError {
    /// An input error of the settings stays [`SimError::Invalid`]; any other failure is
    /// [`SimError::Integration`].
    fn from(e: Box<IntegrationError>) -> Self {
        match e.failure {
            crate::integrate::Failure::Invalid { what, detail } => {
                SimError::Invalid { what, detail }
            }
            _ => SimError::Integration(e),
        }
    }
}

impl From<IntegrationError> for SimError {
    /// As for the boxed error.
    fn from(e: IntegrationError) -> Self {
        SimError::from(Box::new(e))
    }
}

/// The computation a [`SimError::Numerical`] failure happened in (its name begins the
/// message).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// The static equilibrium of the modal model or of the vehicle on a rigid rail.
    StaticEquilibrium,
    /// The FE reference's static equilibrium.
    FeStaticEquilibrium,
    /// The FE track's stiffness matrix.
    FeTrack,
    /// The FE vehicle's effective matrix.
    FeVehicle,
    /// The FE track's effective matrix M + c_C C + c_K K of a time step.
    FeEffectiveMatrix,
    /// The FE contact solve of a time step.
    FeContact,
    /// The FE time stepping (HHT-alpha).
    FeTimeIntegration,
    /// A generalised eigenproblem K x = lambda M x.
    EigenProblem,
    /// The rail static correction (the residual flexibility of the rail modes left out).
    RailStaticCorrection,
    /// The modal receptance's eigen-solve.
    ModalReceptance,
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Stage::StaticEquilibrium => "static equilibrium",
            Stage::FeStaticEquilibrium => "fe static equilibrium",
            Stage::FeTrack => "fe track",
            Stage::FeVehicle => "fe vehicle",
            Stage::FeEffectiveMatrix => "fe effective matrix",
            Stage::FeContact => "fe contact",
            Stage::FeTimeIntegration => "fe time integration",
            Stage::EigenProblem => "eigen problem",
            Stage::RailStaticCorrection => "rail static correction",
            Stage::ModalReceptance => "modal receptance",
        })
    }
}

/// How a numerical method failed: the status it ended with, in the manner of clarabel's
/// `SolverStatus` (`MaxIterations`, `NumericalError`, ...).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NumericalFailure {
    /// An iteration stopped at its limit before meeting its tolerance.
    NotConverged {
        /// The iterations (or sweeps) done, when the method counts them.
        iterations: Option<usize>,
        /// The residual (or last change) at the end, in the quantity's unit, when known.
        residual: Option<f64>,
    },
    /// A matrix to solve with is singular (to rounding).
    Singular,
    /// A matrix that must be symmetric positive definite is not.
    NotPositiveDefinite {
        /// The first failing pivot of the factorisation, when known.
        pivot: Option<usize>,
    },
    /// A value (state, force, acceleration) became NaN or infinite.
    NonFinite,
    /// No finite interval bracketing the sought roots or eigenvalues was found.
    NoBracket,
}

impl fmt::Display for NumericalFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            NumericalFailure::NotConverged {
                iterations,
                residual,
            } => {
                f.write_str("not converged")?;
                if let Some(n) = iterations {
                    write!(f, " in {n} iterations")?;
                }
                if let Some(r) = residual {
                    write!(f, " (residual {r:.3e})")?;
                }
                Ok(())
            }
            NumericalFailure::Singular => f.write_str("singular matrix"),
            NumericalFailure::NotPositiveDefinite { pivot: Some(p) } => {
                write!(f, "not positive definite (pivot {p})")
            }
            NumericalFailure::NotPositiveDefinite { pivot: None } => {
                f.write_str("not positive definite")
            }
            NumericalFailure::NonFinite => f.write_str("NaN or infinite value"),
            NumericalFailure::NoBracket => f.write_str("no finite bracket"),
        }
    }
}
