//! A run end to end and what it writes: the command line, the run driver, the output files and
//! the plots.
//!
//! - [`cli`]: the simulator's commands of the `railmodal` command line;
//! - [`hints`]: the advice (flag or scenario key to change) for each kind of failure, added
//!   where an error is reported;
//! - [`simulate`]: a run: static equilibrium, integration with the modal model or the FE
//!   reference, and the outputs as they are sampled;
//! - [`outputs`]: what a run records: `summary.json` ([`outputs::Summary`]) and the history
//!   (`history.csv`, [`outputs::History`]), [`history_csv`] its writer (on a thread of its
//!   own) and [`csv_number`] its numbers;
//! - [`plots`]: the plots of a run, of a receptance and of the rail modes needed.
//!
//! A new output column or summary key goes in [`outputs`] and is filled in [`simulate`]; a
//! new command goes in [`cli`]. Nothing below this module depends on it.
//!
//! [`cli`] and [`plots`] are there with the feature `plots` (on by default); without it a run
//! draws no plots.

#[cfg(feature = "plots")]
pub mod cli;
pub mod csv_number;
pub mod hints;
pub mod history_csv;
pub mod outputs;
#[cfg(feature = "plots")]
pub mod plots;
pub mod simulate;
