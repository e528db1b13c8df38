//! What every binding shares: running library code with the GIL released and Ctrl-C
//! watched, and converting serde values to and from Python objects.

use std::sync::mpsc;
use std::time::Duration;

use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use railmodal_numeric::CancellationToken;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// How often the waiting thread looks for Ctrl-C while the work runs.
const SIGNAL_POLL: Duration = Duration::from_millis(50);

/// Stack of the worker thread (the libraries' own threads get rayon's or the OS default;
/// this is the main thread's usual size).
const WORKER_STACK: usize = 8 << 20;

/// What [`detached`] returns besides the work's own result.
pub struct Detached<T> {
    /// The work's result.
    pub value: T,
    /// Ctrl-C came while the work ran: `cancel` was cancelled and the work stopped early (or
    /// finished anyway). The caller decides what to return; the pending `KeyboardInterrupt`
    /// is in here.
    pub interrupted: Option<PyErr>,
}

impl<T> Detached<T> {
    /// The value, or the pending `KeyboardInterrupt` if Ctrl-C came while the work ran (a
    /// Ctrl-C is never swallowed, even when the work finished anyway).
    pub fn value_unless_interrupted(self) -> PyResult<T> {
        match self.interrupted {
            Some(e) => Err(e),
            None => Ok(self.value),
        }
    }
}

/// Run `work` on a worker thread with the GIL released; meanwhile this thread wakes every
/// 50 ms to run Python's signal handlers. On Ctrl-C (a `KeyboardInterrupt` from them) it
/// cancels `cancel` — the token the work's run options hold and the library polls to stop
/// cleanly, e.g. a sweep keeping its checkpoint — and waits for the work to return. Each call
/// takes a new token, so a Ctrl-C stops only the call it came in.
/// A panic in `work` becomes a `RuntimeError`, never an abort or a Rust panic in Python.
pub fn detached<T, F>(py: Python<'_>, cancel: &CancellationToken, work: F) -> PyResult<Detached<T>>
where
    T: Send,
    F: FnOnce() -> T + Send,
{
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (done, wait) = mpsc::channel();
            let spawned = std::thread::Builder::new()
                .name("railmodal".into())
                .stack_size(WORKER_STACK)
                .spawn_scoped(scope, move || {
                    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
                    let _ = done.send(result);
                });
            if let Err(e) = spawned {
                return Err(PyRuntimeError::new_err(format!(
                    "cannot start a worker thread: {e}"
                )));
            }
            let mut interrupted = None;
            loop {
                match wait.recv_timeout(SIGNAL_POLL) {
                    Ok(result) => break Ok((result, interrupted)),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if interrupted.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.cancel();
                                interrupted = Some(e);
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        break Err(PyRuntimeError::new_err(
                            "the worker thread ended without a result (internal error)",
                        ))
                    }
                }
            }
        })
    });
    let (result, interrupted) = outcome?;
    match result {
        Ok(value) => Ok(Detached { value, interrupted }),
        Err(panic) => Err(internal_error(panic.as_ref())),
    }
}

/// Run `work` (library code called with the GIL held: conversions, table lookups, the
/// closed-form Hertz) with a panic in it turned into a `RuntimeError`, as [`detached`] does
/// for the long calls; without it PyO3 would raise its `PanicException`, a `BaseException`
/// that `except Exception` does not catch.
pub fn guarded<T>(work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(work))
        .unwrap_or_else(|panic| Err(internal_error(panic.as_ref())))
}

fn internal_error(panic: &(dyn std::any::Any + Send)) -> PyErr {
    PyRuntimeError::new_err(format!(
        "internal error in railmodal (please report it): {}",
        panic_message(panic)
    ))
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = panic.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = panic.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic".to_string()
    }
}

/// The `KeyboardInterrupt` to raise for an interrupted run, with `message` (what was kept).
pub fn keyboard_interrupt(message: String) -> PyErr {
    PyKeyboardInterrupt::new_err(message)
}

/// A serde value as Python objects (structs and maps as dicts, enums as strings, `None` for
/// `Option::None`).
pub fn to_python<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, value)?)
}

/// A serde value from Python objects (a dict for a struct). `what` names the value in errors,
/// which also give the path of the key at fault, e.g. `scenario: track.sleeperz: unknown field`.
pub fn from_python<T: DeserializeOwned>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let mut de = pythonize::Depythonizer::from_object(obj);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let at = if path == "." || path.is_empty() {
            String::new()
        } else {
            format!(" at {path}")
        };
        crate::errors::invalid(what, format!("{inner}{at}"))
    })
}
