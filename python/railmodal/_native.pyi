"""Type stubs of ``railmodal._native``, the Rust extension (PyO3) under the ``railmodal``
package. Use the package's functions; these are its building blocks. SI units throughout
(m, N, Pa, s, rad); arrays are float64 unless noted."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "TableError",
    "SimulationError",
    "__version__",
    "Table",
    "Law",
    "read_table",
    "hertz",
    "solve_contact",
    "default_sweep_config",
    "sweep_config_toml",
    "sweep",
    "default_scenario",
    "scenario_toml",
    "resolve_scenario",
    "simulate",
    "_library_run_seconds",
    "_last_library_seconds",
    "frf",
    "_panic_in_library_code",
]

__version__: str

class TableError(ValueError):
    """A contact table could not be read: damaged, truncated, not a table, or newer."""

class SimulationError(RuntimeError):
    """The time integration failed (diverged)."""

@final
class Table:
    """A contact table in memory."""
    def arrays(self) -> Dict[str, np.ndarray]:
        """Every array of the ``.npy`` export, by its file name."""
    def header(self) -> Dict[str, Any]:
        """The ``header.json`` of the exports as a dict (infinite values are ``None``)."""
    def law(self, model: str) -> Law:
        """The contact law, force model ``"fit"`` or ``"raw"``."""
    def shape(self) -> Tuple[int, int]:
        """(angles, loads)."""

@final
class Law:
    """``tables::ContactLaw`` over equally long 1-D float64 arrays."""
    def force(
        self, alpha_rad: npt.NDArray[np.float64], delta_m: npt.NDArray[np.float64]
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(F (N), dF/d delta_e (N/m)) at (alpha (rad), delta_e (m))."""
    def pressure_centre_offset(
        self, alpha_rad: npt.NDArray[np.float64], force_n: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        """e (m) at (alpha (rad), F (N))."""
    def rigid_drop(self, alpha_rad: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """eta (m) at alpha (rad)."""
    def out_of_range(self) -> Dict[str, int]:
        """``below_load_range``, ``above_load_range``, ``outside_angle_range``."""
    def reset_counters(self) -> None: ...
    def model(self) -> str: ...
    def angle_range(self) -> Tuple[float, float]:
        """(rad)"""
    def load_range(self) -> Tuple[float, float]:
        """(N)"""
    def hertz_constant(self) -> float:
        """(N/m^1.5)"""

def read_table(path: str) -> Table: ...
def hertz(load_n: float, geometry: Optional[Dict[str, Any]] = None) -> Dict[str, float]: ...
def solve_contact(
    angle_rad: float,
    load_n: float,
    geometry: Optional[Dict[str, Any]] = None,
    solver: Optional[str] = None,
    cell_size_m: Optional[Tuple[float, float]] = None,
    cells_across: Optional[int] = None,
) -> Dict[str, Any]: ...
def default_sweep_config() -> Dict[str, Any]: ...
def sweep_config_toml(config: Any = None) -> str: ...
def sweep(
    config: Any,
    out: str,
    angles_deg: Optional[str] = None,
    loads_n: Optional[Sequence[float]] = None,
    resume: bool = False,
    threads: Optional[int] = None,
    progress: bool = True,
) -> Tuple[Table, int, int]:
    """(table, cases solved, cases resumed)."""
def default_scenario() -> Dict[str, Any]: ...
def scenario_toml(scenario: Any = None) -> str: ...
def resolve_scenario(scenario: Any, flags: List[str]) -> Dict[str, Any]: ...
def simulate(
    scenario: Any, flags: List[str], out: Optional[str] = None, progress: bool = False
) -> Tuple[List[str], npt.NDArray[np.float64], Dict[str, Any]]:
    """(history columns, history (samples x columns), summary)."""
def _library_run_seconds(scenario: Any, flags: List[str]) -> float:
    """Wall seconds of the library call ``sim_core::simulate::run_in_memory`` alone."""
def _last_library_seconds() -> float:
    """Wall seconds of the library call inside the last ``simulate`` (the rest of that call
    is the binding's overhead)."""
def _panic_in_library_code(message: str, detached: bool = True) -> None:
    """For the tests: a panic in library code, run detached from the GIL or with it held;
    raises ``RuntimeError`` either way."""
def frf(
    scenario: Any = None,
    x_m: Optional[float] = None,
    f_hz: Optional[npt.NDArray[np.float64]] = None,
    fmin_hz: float = 0.0,
    fmax_hz: float = 3000.0,
    df_hz: float = 1.0,
    method: str = "modal",
    rail_modes: Optional[str] = None,
    elements_per_bay: int = ...,
    rail: int = 0,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.complex128]]:
    """(f (Hz), H (m/N))."""
