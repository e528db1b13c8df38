//! `railmodal._native`: the Rust side of the railmodal Python package (PyO3).
//!
//! A thin layer over the libraries — no physics here. Each function converts its arguments,
//! calls one library entry point with the GIL released and Ctrl-C watched (`convert::detached`), and
//! converts the result into numpy arrays and dicts. The public, documented API is the Python
//! package `railmodal` (`python/railmodal/__init__.py`), which wraps these functions;
//! `python/railmodal/_native.pyi` has their types.
//!
//! Conventions (SPEC §3): SI units in and out (m, N, Pa, s, rad), names ending in their unit;
//! x along the rail in the direction of travel, z up; wheel angle alpha = 0 with the flat's
//! centre at the bottom.
//!
//! Errors: bad input raises `ValueError` with the library's (so the command line's) message,
//! a damaged table `railmodal.TableError` (a `ValueError`), a file the OS refuses `OSError`,
//! a diverged simulation `railmodal.SimulationError`, Ctrl-C `KeyboardInterrupt`. A Rust panic
//! never crosses the boundary: `convert::detached` (and `convert::guarded`, with the GIL held) turns one into a `RuntimeError`.

#![cfg(feature = "python")]
#![forbid(unsafe_code)]

mod contact;
mod convert;
mod errors;
mod receptance;
mod simulation;
mod table;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TableError", py.get_type::<errors::TableError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<table::Table>()?;
    m.add_class::<table::Law>()?;
    m.add_function(wrap_pyfunction!(table::read_table, m)?)?;
    m.add_function(wrap_pyfunction!(contact::hertz, m)?)?;
    m.add_function(wrap_pyfunction!(contact::solve_contact, m)?)?;
    m.add_function(wrap_pyfunction!(contact::default_sweep_config, m)?)?;
    m.add_function(wrap_pyfunction!(contact::sweep_config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(contact::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::default_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::scenario_toml, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::resolve_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::library_run_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::last_library_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(receptance::frf, m)?)?;
    m.add_function(wrap_pyfunction!(panic_in_library_code, m)?)?;
    Ok(())
}

/// For the tests: library code that panics, run as the bindings run library code, detached
/// from the GIL ([`convert::detached`], the long calls) or with it held
/// ([`convert::guarded`]). Raises `RuntimeError` with the panic's message either way.
#[pyfunction]
#[pyo3(name = "_panic_in_library_code", signature = (message, detached=true))]
fn panic_in_library_code(py: Python<'_>, message: String, detached: bool) -> PyResult<()> {
    let never = railmodal_numeric::CancellationToken::new();
    let work = || -> u8 { panic!("{message}") };
    if detached {
        convert::detached(py, &never, work)?;
    } else {
        convert::guarded(|| Ok(work()))?;
    }
    Ok(())
}
