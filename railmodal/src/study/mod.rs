//! Impact studies (`railmodal study STUDY.toml --out DIR`): the product of lists of speeds,
//! flats, strike positions, wheel radii, vehicles, contact laws and track models, each run a
//! `railmodal simulate` of the base scenario past one passage of the flat.
//!
//! - [`definition`]: the study file and its grid ([`definition::EXAMPLE_TOML`]);
//! - [`placement`]: each run's scenario, with the strike placed by phase in a sleeper bay;
//! - [`table_cache`]: the contact tables built on demand for `contact = "table"`;
//! - [`runner`]: the runs in parallel, the checkpoint, resume, shards and their merge;
//! - [`results`]: the results file, one row a run;
//! - [`plots`]: the figures.

pub mod definition;
pub mod placement;
pub mod plots;
pub mod results;
pub mod runner;
pub mod table_cache;

pub use definition::{Study, StudyFile, EXAMPLE_TOML};
pub use runner::{merge_parts, run_study, StudyOptions, StudyReport};
