//! The front end's advice for a case that failed: which setting to change, keyed by the kind of
//! failure ([`SolveFailure`], [`ContactError`]).
//!
//! The solvers and the case driver say what went wrong in their own terms (a status, a cell
//! count, a box that kept growing); the setting that cures it is named here, in the words of
//! the front end that reports it: the command line's flags, or the Python bindings' keyword
//! arguments. Configuration keys (`[solver.qp] max_iter`) are the same in both. A renamed flag
//! or argument changes this file only.

use crate::error::{ContactError, SolveFailure};

/// Who reports the error, and so which words name a setting.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Front {
    /// `contact-precompute` and `railmodal`: flags (`--solver cg`) and config keys.
    CommandLine,
    /// The Python package: keyword arguments (`solver="cg"`), geometry and config keys.
    Python,
}

impl Front {
    /// How this front end names a setting of a case: `(flag, keyword)` picked by the front.
    fn say<'a>(self, flag: &'a str, keyword: &'a str) -> &'a str {
        match self {
            Front::CommandLine => flag,
            Front::Python => keyword,
        }
    }
}

/// The advice for `e`'s kind of failure, empty or beginning with "; " or " (" (to follow its
/// message). An [`ContactError::Abandoned`] sweep is advised as the case failure inside it.
pub fn hint(e: &ContactError, front: Front) -> String {
    match e {
        ContactError::SolverFailed {
            solver, failure, ..
        } => solve_hint(failure, solver, front),
        ContactError::GridTooLarge { .. } => format!(
            "; use a coarser mesh (a larger {}, fewer {}) or raise max_cells if the memory \
             allows",
            front.say("--cell-size-m", "cell_size_m"),
            front.say("--cells-across", "cells_across"),
        ),
        ContactError::BoxDidNotSettle { .. } => format!(
            " (check {})",
            front.say(
                "--flat-length-m and --profile-csv",
                "the geometry's flat_length_m and profile_csv"
            )
        ),
        ContactError::Abandoned { error, .. } => hint(error, front),
        _ => String::new(),
    }
}

/// `e`'s message with its advice ([`hint`]) where it reads best, as the user is shown it.
pub fn render(e: &ContactError, front: Front) -> String {
    match e {
        // The advice belongs to the failed case, before the note on the removed checkpoint.
        ContactError::Abandoned { error, checkpoint } => ContactError::Abandoned {
            error: Box::new(ContactError::Usage(render(error, front))),
            checkpoint: checkpoint.clone(),
        }
        .to_string(),
        e => format!("{e}{}", hint(e, front)),
    }
}

/// The advice for a solver that stopped short of a solution: the solver's own keys, a
/// coarser mesh or the other solver.
fn solve_hint(failure: &SolveFailure, solver: &str, front: Front) -> String {
    use clarabel::solver::SolverStatus;
    match failure {
        SolveFailure::MaxIterations { .. } => {
            format!("; raise {solver}.max_iter or loosen {solver}.tolerance")
        }
        SolveFailure::NonFinite => "; check the geometry and the load".into(),
        SolveFailure::Qp(
            SolverStatus::AlmostSolved
            | SolverStatus::InsufficientProgress
            | SolverStatus::NumericalError,
        ) => {
            "; the tolerance may be too tight for this mesh: loosen qp.tolerance (e.g. 1e-8)".into()
        }
        SolveFailure::GridTooLarge { .. } => format!(
            "; use {}, a coarser mesh ({}) or raise qp.max_cells",
            front.say("--solver cg", "solver=\"cg\""),
            front.say("--cells-across, --cell-size-m", "cells_across, cell_size_m"),
        ),
        SolveFailure::Qp(_) | SolveFailure::QpSetup(_) => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn failed(failure: SolveFailure, solver: &'static str) -> ContactError {
        ContactError::SolverFailed {
            solver,
            failure,
            angle_deg: 0.0,
            load_n: 1e5,
            cells: 9,
        }
    }

    /// The message reads "status ...; hint" once, the hint naming the solver's own keys; the
    /// library's message names no setting.
    #[test]
    fn solver_failures_render_their_status_and_one_hint() {
        let cases = [
            (
                SolveFailure::MaxIterations { limit: 7 },
                "cg",
                "MaxIterations (7)",
                "cg.max_iter",
            ),
            (SolveFailure::NonFinite, "cg", "non-finite", "the load"),
            (
                SolveFailure::Qp(clarabel::solver::SolverStatus::InsufficientProgress),
                "qp",
                "InsufficientProgress",
                "qp.tolerance",
            ),
            (
                SolveFailure::GridTooLarge { cells: 9, limit: 4 },
                "qp",
                "9 cells refused",
                "--solver cg",
            ),
        ];
        for (failure, solver, status, advice) in cases {
            let e = failed(failure, solver);
            let message = e.to_string();
            assert!(
                message.contains(status) && !message.contains(advice),
                "{message}"
            );
            assert!(!message.contains("; "), "{message}");
            let shown = render(&e, Front::CommandLine);
            assert!(shown.contains(status) && shown.contains(advice), "{shown}");
            assert_eq!(shown.matches("; ").count(), 1, "{shown}");
            assert!(!shown.contains(";;") && !shown.contains("; ;"), "{shown}");
        }
    }

    /// Python users are told the keyword arguments, never a flag.
    #[test]
    fn python_advice_names_keyword_arguments_not_flags() {
        let grid = failed(SolveFailure::GridTooLarge { cells: 9, limit: 4 }, "qp");
        let too_fine = ContactError::GridTooLarge {
            solver: "cg",
            cells: "9".into(),
            dx: 1e-7,
            dy: 1e-7,
            limit: 4,
            angle_deg: 0.0,
            load_n: 1e5,
        };
        let unsettled = ContactError::BoxDidNotSettle {
            angle_deg: 0.0,
            load_n: 1e5,
            attempts: 6,
            cells: 9,
        };
        for e in [&grid, &too_fine, &unsettled] {
            let cli = render(e, Front::CommandLine);
            let python = render(e, Front::Python);
            assert!(cli.contains("--"), "{cli}");
            assert!(!python.contains("--"), "{python}");
            assert!(!e.to_string().contains("--"), "{e}");
        }
        assert!(render(&grid, Front::Python).contains("solver=\"cg\""));
        assert!(render(&too_fine, Front::Python).contains("cell_size_m"));
    }

    /// An abandoned sweep shows the case's advice before the note on its checkpoint.
    #[test]
    fn an_abandoned_sweep_is_advised_as_its_failed_case() {
        let e = ContactError::Abandoned {
            error: Box::new(failed(SolveFailure::MaxIterations { limit: 7 }, "cg")),
            checkpoint: "out.rmct.partial".into(),
        };
        let shown = render(&e, Front::CommandLine);
        let advice = shown.find("raise cg.max_iter").expect(&shown);
        assert!(advice < shown.find("checkpoint").unwrap(), "{shown}");
    }
}
