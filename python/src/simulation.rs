//! Simulations (`sim-core`): the scenario as a dict or a TOML file, the overrides as the
//! flags of `railmodal simulate` (applied by the CLI's own code, so names, rules and messages
//! are the command line's), and the run in memory ([`sim_core::io::simulate::run_in_memory`]) or
//! into an output directory ([`sim_core::io::simulate::run`]), exactly as the CLI runs it.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use railmodal_numeric::{CancellationToken, Observer};
use sim_core::io::cli::TerminalProgress;
use sim_core::io::simulate::{run, run_in_memory, RunOptions, RunResult};
use sim_core::run::scenario::Scenario;

use crate::convert::{detached, from_python, guarded, keyboard_interrupt, to_python};
use crate::errors;

/// A scenario from `None` (the built-in benchmark), a dict (the keys of the scenario file)
/// or the path of a TOML file.
pub fn load_scenario(scenario: Option<&Bound<'_, PyAny>>) -> PyResult<Scenario> {
    match scenario {
        None => Ok(Scenario::benchmark()),
        Some(s) if s.is_none() => Ok(Scenario::benchmark()),
        Some(s) if s.is_instance_of::<PyDict>() => from_python(s, "scenario"),
        Some(s) => {
            let path: PathBuf = s.extract()?;
            Scenario::from_file(&path).map_err(errors::sim)
        }
    }
}

/// The scenario with the simulate flags (command-line words) applied.
fn scenario_with(scenario: Option<&Bound<'_, PyAny>>, flags: Vec<String>) -> PyResult<Scenario> {
    let s = load_scenario(scenario)?;
    sim_core::io::cli::apply_simulate_flags(s, flags).map_err(errors::sim)
}

/// The built-in benchmark scenario (`railmodal scenario --default`) as a dict.
#[pyfunction]
pub fn default_scenario(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    guarded(|| to_python(py, &Scenario::benchmark()))
}

/// A scenario (dict, path or `None`) as TOML text that `railmodal simulate` reads.
#[pyfunction]
#[pyo3(signature = (scenario=None))]
pub fn scenario_toml(scenario: Option<&Bound<'_, PyAny>>) -> PyResult<String> {
    guarded(|| {
        let s = load_scenario(scenario)?;
        toml::to_string(&s).map_err(|e| errors::invalid("scenario", e))
    })
}

/// The scenario with the flags applied, as a dict (what `simulate` would run).
#[pyfunction]
#[pyo3(signature = (scenario, flags))]
pub fn resolve_scenario<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    flags: Vec<String>,
) -> PyResult<Bound<'py, PyAny>> {
    guarded(|| {
        let s = scenario_with(scenario, flags)?;
        s.validate().map_err(errors::sim)?;
        to_python(py, &s)
    })
}

/// Run a simulation; returns (history column names, history (samples x columns), summary).
/// With `out`, writes history.csv, summary.json and the plots there, as the CLI does.
#[pyfunction]
#[pyo3(signature = (scenario, flags, out=None, progress=false))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyAny>>,
    flags: Vec<String>,
    out: Option<PathBuf>,
    progress: bool,
) -> PyResult<(Vec<String>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    guarded(|| {
        let s = scenario_with(scenario, flags)?;
        let cancel = CancellationToken::new();
        let bar = TerminalProgress::simulation(progress);
        let ran = detached(py, &cancel, || {
            let start = Instant::now();
            let r = match &out {
                Some(dir) => run(
                    &s,
                    &RunOptions {
                        out: dir.clone(),
                        progress: bar.clone(),
                        cancel: cancel.clone(),
                    },
                ),
                None => run_in_memory(&s, &bar, &cancel),
            };
            LAST_LIBRARY_SECONDS.store(start.elapsed().as_secs_f64().to_bits(), Ordering::Relaxed);
            // The history as one row-major block, still without the GIL.
            r.map(|mut result| {
                let flat: Vec<f64> = std::mem::take(&mut result.history.rows)
                    .into_iter()
                    .flatten()
                    .collect();
                (result, flat)
            })
        })?;
        let (result, flat): (RunResult, Vec<f64>) = match (ran.value, ran.interrupted) {
            (Ok(done), None) => done,
            (Err(e), None) => return Err(errors::sim(e)),
            (Err(_), Some(interrupt)) => return Err(interrupt),
            (Ok((result, _)), Some(_)) => {
                let at = result.summary.simulated_s;
                let kept = match &out {
                    Some(dir) => {
                        format!("history.csv and summary.json in {} hold it", dir.display())
                    }
                    None => "pass out=DIR to keep partial runs".to_string(),
                };
                return Err(keyboard_interrupt(format!(
                    "simulation interrupted at t = {at} s; {kept}"
                )));
            }
        };
        let columns = result.history.columns.clone();
        let cols = columns.len();
        let rows = flat.len().checked_div(cols).unwrap_or(0);
        let data = PyArray1::from_vec(py, flat)
            .reshape([rows, cols])?
            .into_any();
        // Through JSON, so that the summary is what summary.json holds (fixed-size arrays as
        // lists, not tuples).
        let summary = serde_json::to_value(&result.summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        let summary = to_python(py, &summary)?;
        Ok((columns, data, summary))
    })
}

/// Seconds the library call of the last [`simulate`] took (`f64` bits).
static LAST_LIBRARY_SECONDS: AtomicU64 = AtomicU64::new(0);

/// Seconds the library call (`run_in_memory` or `run`) of the last `simulate` took, timed
/// inside that call: the rest of the call's time is the binding's overhead (scenario and
/// flags converted, worker thread, history and summary converted to numpy and dicts), which
/// the overhead benchmark measures this way within one call, free of the machine's load.
#[pyfunction]
#[pyo3(name = "_last_library_seconds")]
pub fn last_library_seconds() -> f64 {
    f64::from_bits(LAST_LIBRARY_SECONDS.load(Ordering::Relaxed))
}

/// Seconds the library call alone takes for this run (no conversion, no Python): what the
/// overhead benchmark (`python/bench/overhead.py`) compares `simulate` with.
#[pyfunction]
#[pyo3(name = "_library_run_seconds", signature = (scenario, flags))]
pub fn library_run_seconds(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    flags: Vec<String>,
) -> PyResult<f64> {
    guarded(|| {
        let s = scenario_with(scenario, flags)?;
        let (seconds, r) = py.detach(|| {
            let start = Instant::now();
            let r = run_in_memory(&s, &Observer::none(), &CancellationToken::new());
            (start.elapsed().as_secs_f64(), r)
        });
        r.map_err(errors::sim)?;
        Ok(seconds)
    })
}
