"""railmodal: wheel-flat contact tables, contact solves, vehicle-track simulations and track
receptances, as numpy arrays.

A thin layer over the Rust libraries of railmodal (``tables``, ``contact-precompute``,
``sim-core``): every number comes from the same code as the command-line tools
``contact-precompute`` and ``railmodal``, so results are bit-identical to theirs.

Conventions (as everywhere in railmodal):

* SI units in and out: m, N, Pa, s, rad. A name ending in ``_deg`` or ``_kmh`` is the only
  exception (degrees, km/h), as on the command line.
* x runs along the rail in the direction of travel, y is transverse, z is vertical **up**.
* Wheel angle alpha: 0 when the flat's centre is at the bottom (a fresh flat parallel to the
  rail), > 0 once the flat's centre has passed the contact: alpha = (x_wheel - x_flat) / R.
* Rigid drop eta(alpha) >= 0: how far the wheel centre drops, relative to a round wheel, when
  the undeformed wheel touches the undeformed rail. Elastic approach delta_e: the further
  approach after first touch, on which the force depends. Pressure-centre offset
  e(alpha, F): from the wheel centre's vertical projection to the resultant, + forward.
* Wheels are numbered 1, 2, ... from the front wheelset, right wheel first.

Errors: bad input raises ``ValueError`` with the command line's message (it names the flag or
key and the allowed range); a damaged table raises :class:`TableError` (a ``ValueError``); a
file the OS refuses an ``OSError``; a diverged simulation :class:`SimulationError`. Ctrl-C
raises ``KeyboardInterrupt`` after the work stopped cleanly (a sweep keeps its checkpoint).
Long calls release the GIL.
"""

from __future__ import annotations

import os
import re
from typing import Any, Dict, List, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import SimulationError, TableError

__version__: str = _native.__version__

__all__ = [
    "ContactLaw",
    "ContactTable",
    "Receptance",
    "SimulationError",
    "SimulationResult",
    "TableError",
    "default_scenario",
    "default_sweep_config",
    "frf",
    "hertz",
    "read_table",
    "resolve_scenario",
    "scenario_toml",
    "simulate",
    "solve_contact",
    "sweep",
    "sweep_config_toml",
]

PathLike = Union[str, "os.PathLike[str]"]
ArrayLike = Union[float, Sequence[float], np.ndarray]

# ---------------------------------------------------------------------------------------------
# Contact tables


class ContactTable:
    """A contact table (``.rmct``) written by ``contact-precompute sweep`` or :func:`sweep`.

    The array attributes have the names, dtypes, shapes and values of the files of
    ``contact-precompute export --npy`` (float64 unless noted; ``n`` angles, ``m`` loads):

    ==============================  ===========  =================================================
    attribute                       shape        content
    ==============================  ===========  =================================================
    ``angles_rad``                  (n,)         wheel angles alpha of the solves (rad)
    ``loads_n``                     (m,)         loads F of the solves (N)
    ``rigid_drop_m``                (n,)         rigid drop eta(alpha) (m)
    ``rigid_contact_x_m``           (n,)         x of the rigid first touch from the wheel centre (m)
    ``k``                           (n,)         fitted k of F = k delta_e^gamma (N/m^gamma)
    ``gamma``                       (n,)         fitted exponent gamma (-)
    ``k_hertz``                     (n,)         Hertz constant of the round wheel (N/m^1.5)
    ``fit_residual``                (n,)         RMS residual of the fit in log space (-)
    ``rigid_drop_fine_angles_rad``  (k,)         the fine eta curve's angles (rad)
    ``rigid_drop_fine_m``           (k,)         the fine eta curve (m)
    ``elastic_approach_m``          (n, m)       delta_e(alpha, F) (m)
    ``total_approach_m``            (n, m)       eta + delta_e (m)
    ``pressure_centre_x_m``         (n, m)       e(alpha, F) (m), + forward
    ``pressure_centre_y_m``         (n, m)       pressure centre y (m)
    ``contact_area_m2``             (n, m)       contact area (m^2)
    ``max_pressure_pa``             (n, m)       peak pressure (Pa)
    ``iterations``                  (n, m)       solver iterations (int64)
    ``cells``                       (n, m)       cells of the final mesh (int64)
    ``complementarity_violation``   (n, m)       largest relative violation of the contact conditions
    ``patch_x_m``, ``patch_y_m``    (n, m, 2)    extent of the loaded cells [min, max] (m)
    ``cell_size_m``                 (n, m, 2)    cell size [dx, dy] (m)
    ==============================  ===========  =================================================

    ``header`` is the dict of the export's ``header.json``: ``software_version``,
    ``geometry`` (radii, tread ``surface``, materials), ``solver`` (solver, tolerance, mesh
    rule), ``format_version``, ``n_angles``, ``n_loads``, ``angle_range_rad``,
    ``load_range_n``, ``round_wheel_hertz_constant``. As in the JSON file, an infinite value
    (the transverse radius of a cylindrical tread) is ``None``.
    """

    angles_rad: np.ndarray
    loads_n: np.ndarray
    rigid_drop_m: np.ndarray
    rigid_contact_x_m: np.ndarray
    k: np.ndarray
    gamma: np.ndarray
    k_hertz: np.ndarray
    fit_residual: np.ndarray
    rigid_drop_fine_angles_rad: np.ndarray
    rigid_drop_fine_m: np.ndarray
    elastic_approach_m: np.ndarray
    total_approach_m: np.ndarray
    pressure_centre_x_m: np.ndarray
    pressure_centre_y_m: np.ndarray
    contact_area_m2: np.ndarray
    max_pressure_pa: np.ndarray
    iterations: np.ndarray
    cells: np.ndarray
    complementarity_violation: np.ndarray
    patch_x_m: np.ndarray
    patch_y_m: np.ndarray
    cell_size_m: np.ndarray
    header: Dict[str, Any]
    path: Optional[str]
    """The file the table was read from or written to."""
    sweep_summary: Optional[Dict[str, int]]
    """For a table from :func:`sweep`: ``{"solved": cases solved, "resumed": cases taken
    from the checkpoint}``; else ``None``."""

    #: Names of the array attributes (the ``.npy`` export's files).
    ARRAYS: Tuple[str, ...] = (
        "angles_rad", "loads_n", "rigid_drop_m", "rigid_contact_x_m", "k", "gamma", "k_hertz",
        "fit_residual", "rigid_drop_fine_angles_rad", "rigid_drop_fine_m",
        "elastic_approach_m", "total_approach_m", "pressure_centre_x_m", "pressure_centre_y_m",
        "contact_area_m2", "max_pressure_pa", "iterations", "cells",
        "complementarity_violation", "patch_x_m", "patch_y_m", "cell_size_m",
    )  # fmt: skip

    def __init__(self, native: "_native.Table", path: Optional[PathLike] = None,
                 sweep_summary: Optional[Dict[str, int]] = None) -> None:
        self._native = native
        self.path = os.fspath(path) if path is not None else None
        self.sweep_summary = sweep_summary
        for name, value in native.arrays().items():
            setattr(self, name, value)
        self.header = native.header()

    @property
    def shape(self) -> Tuple[int, int]:
        """(angles, loads)."""
        return self._native.shape()

    def arrays(self) -> Dict[str, np.ndarray]:
        """The array attributes as a dict, keyed like the ``.npy`` export's files."""
        return {name: getattr(self, name) for name in self.ARRAYS}

    def law(self, model: str = "fit") -> "ContactLaw":
        """The interpolated contact law a simulator evaluates (``tables::ContactLaw``).

        ``model``: ``"fit"`` — each angle's fit F = k delta_e^gamma (the paper's, default) —
        or ``"raw"`` — monotone cubic (PCHIP) interpolation of the tabulated points.
        Between table angles the force is interpolated linearly in alpha; outside the angle
        range the round-wheel Hertz law applies (e = 0, eta = 0); outside the load range the
        force is continued by the power law and e held at the end load. Those evaluations
        are counted, see :meth:`ContactLaw.out_of_range`.
        """
        return ContactLaw(self._native.law(model))

    def __repr__(self) -> str:
        g = self.header["geometry"]
        n, m = self.shape
        return (f"ContactTable({n} angles x {m} loads, R {g['wheel_radius_m']} m, "
                f"surface {g['surface']!r}, path {self.path!r})")


def read_table(path: PathLike) -> ContactTable:
    """Read and check a contact table file (``.rmct``).

    Raises :class:`TableError` if the file is damaged, truncated, not a table or of a newer
    format, and ``FileNotFoundError``/``OSError`` if it cannot be read.
    """
    return ContactTable(_native.read_table(os.fspath(path)), path)


def _f64(x: ArrayLike) -> np.ndarray:
    return np.asarray(x, dtype=np.float64)


def _count(name: str, value: Any, flag: Optional[str] = None) -> Optional[int]:
    """A count argument (``None`` passes): an int >= 0, else ``ValueError`` naming it (a
    negative or huge value would otherwise be an ``OverflowError`` of the conversion)."""
    if value is None:
        return None
    what = f"{name} ({flag})" if flag else name
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"invalid {what}: {value!r}; allowed an integer >= 0")
    if not 0 <= int(value) < 2**32:
        raise ValueError(f"invalid {what}: {value}; allowed an integer from 0 to 2^32 - 1")
    return int(value)


def _required_count(name: str, value: Any, flag: Optional[str] = None) -> int:
    """A count argument that must be given: as :func:`_count`, and ``None`` is refused."""
    count = _count(name, value, flag)
    if count is None:
        what = f"{name} ({flag})" if flag else name
        raise ValueError(f"invalid {what}: None; allowed an integer >= 0")
    return count


def _out(values: np.ndarray, shape: Tuple[int, ...]) -> Union[float, np.ndarray]:
    values = values.reshape(shape)
    return float(values) if values.ndim == 0 else values


class ContactLaw:
    """A table's contact law. Every method takes scalars or arrays, broadcast against each
    other as numpy broadcasts, and returns a float for scalar arguments, else an array of the
    broadcast shape. Values are those of the Rust interpolation (``tables::ContactLaw``), bit
    for bit. delta_e <= 0 is loss of contact: F = 0. A NaN argument gives NaN.
    """

    def __init__(self, native: "_native.Law") -> None:
        self._native = native

    def _pair(self, a: ArrayLike, b: ArrayLike) -> Tuple[np.ndarray, np.ndarray, Tuple[int, ...]]:
        a, b = np.broadcast_arrays(_f64(a), _f64(b))
        shape = a.shape
        return np.ascontiguousarray(a).ravel(), np.ascontiguousarray(b).ravel(), shape

    def force_and_stiffness(self, alpha_rad: ArrayLike, delta_m: ArrayLike
                            ) -> Tuple[Union[float, np.ndarray], Union[float, np.ndarray]]:
        """(F (N), dF/d delta_e (N/m)) at wheel angle ``alpha_rad`` (rad) and elastic approach
        ``delta_m`` (m)."""
        a, d, shape = self._pair(alpha_rad, delta_m)
        f, k = self._native.force(a, d)
        return _out(f, shape), _out(k, shape)

    def force(self, alpha_rad: ArrayLike, delta_m: ArrayLike) -> Union[float, np.ndarray]:
        """Contact force F (N) at wheel angle ``alpha_rad`` (rad) and elastic approach
        ``delta_m`` (m)."""
        return self.force_and_stiffness(alpha_rad, delta_m)[0]

    def stiffness(self, alpha_rad: ArrayLike, delta_m: ArrayLike) -> Union[float, np.ndarray]:
        """Contact stiffness dF/d delta_e (N/m) at ``alpha_rad`` (rad), ``delta_m`` (m)."""
        return self.force_and_stiffness(alpha_rad, delta_m)[1]

    def pressure_centre_offset(self, alpha_rad: ArrayLike, force_n: ArrayLike
                               ) -> Union[float, np.ndarray]:
        """Pressure-centre offset e (m, + forward of the wheel centre) at ``alpha_rad`` (rad)
        and contact force ``force_n`` (N): bilinear in (alpha, F)."""
        a, f, shape = self._pair(alpha_rad, force_n)
        return _out(self._native.pressure_centre_offset(a, f), shape)

    def rigid_drop(self, alpha_rad: ArrayLike) -> Union[float, np.ndarray]:
        """Rigid drop eta (m) at ``alpha_rad`` (rad), from the table's fine curve."""
        a = _f64(alpha_rad)
        return _out(self._native.rigid_drop(np.ascontiguousarray(a).ravel()), a.shape)

    def out_of_range(self) -> Dict[str, int]:
        """Evaluations outside the table since the law was made or last reset:
        ``below_load_range`` and ``above_load_range`` (delta_e or F beyond the tabulated
        loads: extrapolated) and ``outside_angle_range`` (the round-wheel law was used)."""
        return dict(self._native.out_of_range())

    def reset_counters(self) -> None:
        """Set the out-of-range counts to zero."""
        self._native.reset_counters()

    @property
    def model(self) -> str:
        """``"fit"`` or ``"raw"``."""
        return self._native.model()

    @property
    def angle_range_rad(self) -> Tuple[float, float]:
        """The table's angle range [first, last] (rad)."""
        return self._native.angle_range()

    @property
    def load_range_n(self) -> Tuple[float, float]:
        """The table's load range [smallest, largest] (N)."""
        return self._native.load_range()

    @property
    def hertz_constant(self) -> float:
        """The round-wheel Hertz constant used outside the angle range (N/m^1.5)."""
        return self._native.hertz_constant()

    def __repr__(self) -> str:
        return f"ContactLaw(model={self.model!r}, angles {self.angle_range_rad} rad)"


# ---------------------------------------------------------------------------------------------
# Contact solves and sweeps


def hertz(load_n: float, geometry: Optional[Dict[str, Any]] = None) -> Dict[str, float]:
    """Closed-form Hertz contact of the round wheel (``contact-precompute hertz --json``).

    ``geometry``: the keys of a sweep configuration's ``[geometry]`` (see
    :func:`solve_contact`); flat keys are ignored. Returns ``semi_axis_x_m``,
    ``semi_axis_y_m`` (m), ``max_pressure_pa`` (Pa), ``approach_m`` (m) and
    ``hertz_constant`` (N/m^1.5).
    """
    return _native.hertz(float(load_n), geometry)


def solve_contact(geometry: Optional[Dict[str, Any]] = None, *, angle_rad: float,
                  load_n: float, solver: str = "cg",
                  cell_size_m: Union[None, float, Tuple[float, float]] = None,
                  cells_across: Optional[int] = None) -> Dict[str, Any]:
    """Solve one normal-contact case (``contact-precompute solve --json``).

    ``geometry``: a dict with any of the keys of ``[geometry]`` (all SI, defaults the
    paper's): ``wheel_radius_m`` (0.5), ``flat`` (``"none"``, ``"fresh"`` (default) or
    ``"rounded"``), ``flat_length_m`` (0.0927 fresh, 0.15 rounded), ``flat_depth_m``
    (rounded only), ``profile_csv`` (a tread profile file instead of the flat),
    ``rail_crown_radius_m`` (0.3), ``wheel_transverse_radius_m`` (inf), ``young_pa``
    (210e9), ``poisson`` (0.3), ``rail_young_pa``, ``rail_poisson``. ``angle_rad``: wheel
    angle alpha (rad); ``load_n``: normal load (N); ``solver``: ``"cg"`` (fast, default) or
    ``"qp"`` (clarabel, the reference); ``cell_size_m``: DX or (DX, DY) (m) instead of the
    mesh rule; ``cells_across``: cells across the patch (mesh rule).

    Returns the keys of the CLI's JSON — ``angle_rad``, ``load_n``, ``rigid_drop_m``,
    ``rigid_contact_x_m``, ``elastic_approach_m``, ``total_approach_m``,
    ``pressure_centre_x_m``, ``pressure_centre_y_m``, ``contact_area_m2``,
    ``max_pressure_pa``, ``patch_x_m`` [min, max], ``patch_y_m``,
    ``equivalent_semi_axis_x_m``, ``equivalent_semi_axis_y_m`` (the semi-axes of the Hertz
    pressure with the same second moments, m), ``cells``, ``cell_size_m`` [dx, dy],
    ``solver``, ``iterations``, ``complementarity_violation``, ``solves`` — plus the
    pressure field: ``pressure_pa`` (Pa), shape (ny, nx), with its cell centres ``x_m`` (nx,)
    and ``y_m`` (ny,) (m, from the wheel centre's projection), so that
    ``plt.pcolormesh(r["x_m"], r["y_m"], r["pressure_pa"])`` shows the patch.
    """
    cell: Optional[Tuple[float, float]] = None
    if isinstance(cell_size_m, tuple):
        dx, dy = cell_size_m
        cell = (float(dx), float(dy))
    elif cell_size_m is not None and np.ndim(cell_size_m) == 0:
        cell = (float(cell_size_m), float(cell_size_m))
    elif cell_size_m is not None:
        dx, dy = (float(c) for c in np.asarray(cell_size_m, dtype=np.float64).ravel())
        cell = (dx, dy)
    return _native.solve_contact(float(angle_rad), float(load_n), geometry, solver, cell,
                                 _count("cells_across", cells_across))


def default_sweep_config() -> Dict[str, Any]:
    """The ``paper`` preset as a dict with the keys of ``contact-precompute config``:
    ``geometry`` (``None`` for a default), ``sweep`` (``angles_deg`` ``"MIN:STEP:MAX"`` in
    degrees, ``loads_n`` (N)), ``solver`` and ``case`` (the adaptive box and mesh rule).
    Edit it and pass it to :func:`sweep`."""
    return _native.default_sweep_config()


def sweep_config_toml(config: Union[None, PathLike, Dict[str, Any]] = None) -> str:
    """A sweep configuration as the commented TOML of ``contact-precompute config``, every
    default filled in (``contact-precompute sweep --config FILE`` reads it)."""
    return _native.sweep_config_toml(_config_arg(config))


def _config_arg(config: Union[None, PathLike, Dict[str, Any]]) -> Any:
    if config is None or isinstance(config, dict):
        return config
    return os.fspath(config)


def sweep(config: Union[None, PathLike, Dict[str, Any]] = None, *, out: PathLike,
          angles_deg: Optional[str] = None, loads_n: Optional[Sequence[float]] = None,
          resume: bool = False, threads: Optional[int] = None,
          progress: bool = True) -> ContactTable:
    """Sweep wheel angles x loads and write a contact table to ``out``
    (``contact-precompute sweep``); returns the table.

    ``config``: a dict like :func:`default_sweep_config`'s, the path of a TOML file
    (``contact-precompute config``), or ``None`` for the ``paper`` preset. ``angles_deg``
    (``"MIN:STEP:MAX"``, degrees) and ``loads_n`` (N, increasing) override the
    configuration's grid, as the CLI flags do. ``threads``: worker threads (default all
    cores); the table's bytes do not depend on it. ``progress``: a progress bar on stderr
    (shown only on a terminal).

    The sweep releases the GIL. Cases are checkpointed to ``out + ".partial"`` as they
    finish; Ctrl-C stops it (``KeyboardInterrupt``) after the cases in flight, keeping the
    checkpoint: call again with ``resume=True`` to finish, without recomputing a case — the
    table comes out byte-identical.
    """
    native, solved, resumed = _native.sweep(
        _config_arg(config), os.fspath(out), angles_deg,
        None if loads_n is None else [float(f) for f in loads_n], resume,
        _count("threads", threads, "--threads"), progress)
    return ContactTable(native, out, {"solved": solved, "resumed": resumed})


# ---------------------------------------------------------------------------------------------
# Simulations


def default_scenario() -> Dict[str, Any]:
    """The built-in benchmark scenario (``railmodal scenario --default``) as a dict: the
    paper's Table 1 track (51 sleepers at 0.65 m, 32.5 m rails, 90 modes per rail), one
    wheelset at 100 km/h with a 150 mm x 2.15 mm rounded flat, Hertz contact. Its keys are
    the scenario file's tables (``track``, ``vehicle``, ``contact``, ``irregularity``,
    ``run``, ``solver``, ``output``, ``fe``); ``None`` is a key left at its default."""
    return _native.default_scenario()


def scenario_toml(scenario: Union[None, PathLike, Dict[str, Any]] = None) -> str:
    """A scenario (dict, TOML path or ``None`` for the benchmark) as TOML that
    ``railmodal simulate FILE`` reads."""
    return _native.scenario_toml(_scenario_arg(scenario))


def _scenario_arg(scenario: Union[None, PathLike, Dict[str, Any]]) -> Any:
    if scenario is None or isinstance(scenario, dict):
        return scenario
    return os.fspath(scenario)


def _flags(overrides: Dict[str, Any]) -> List[str]:
    """Overrides named like the CLI flags (``speed_kmh=50``) as command-line words
    (``--speed-kmh=50``). Floats are written in Python's shortest round-trip form, which Rust
    reads back to the same float."""
    words = []
    for key, value in overrides.items():
        if value is None:
            continue
        flag = "--" + key.replace("_", "-")
        if isinstance(value, bool):
            if value:
                words.append(flag)
            continue
        words.append(f"{flag}={_word(key, value)}")
    return words


def _word(key: str, value: Any) -> str:
    """A flag's value as the command-line word the CLI's parser reads (strings, such as
    ``"auto"``, pass through unchanged: the Rust side decides what is allowed)."""
    if isinstance(value, ContactTable):
        if value.path is None:
            raise ValueError(f"invalid {key}: the table has no file; pass its path")
        return str(value.path)
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return str(int(value))
    if isinstance(value, os.PathLike):
        return os.fsdecode(value)
    return str(value)


def resolve_scenario(scenario: Union[None, PathLike, Dict[str, Any]] = None,
                     **overrides: Any) -> Dict[str, Any]:
    """The scenario :func:`simulate` would run with these overrides, checked, as a dict."""
    return _native.resolve_scenario(_scenario_arg(scenario), _flags(overrides))


_SEAT = re.compile(r"rail_seat_force_n_s(\d+)_r(\d+)$")


class SimulationResult:
    """The history and summary of a run (``history.csv`` and ``summary.json``).

    * ``t_s`` (samples,): output times (s).
    * ``x_m``, ``force_n``, ``wheel_z_m``, ``rail_z_m`` (wheels, samples): per wheel (row w
      is wheel w + 1) the wheel centre's x (m), the contact force (N, >= 0), the wheel's and
      the rail's vertical displacement under it (m, z up: negative is down).
    * ``rail_seat_force_n`` (seats, samples): railpad forces (N, compression > 0) of the
      recorded rail seats ``rail_seats``, a list of (sleeper, rail), both 1-based.
    * ``summary``: the ``summary.json`` dict — ``static_contact_force_n``,
      ``static_rail_deflection_m``, ``peak_contact_force_n``, ``min_contact_force_n``,
      ``loss_of_contact_s`` (lists over wheels), ``steps``, ``wall_time_s``, ``status``, ...
    * ``columns`` and ``history`` (samples, columns): ``history.csv`` as a table, its values
      bit-identical to those the CLI writes.
    """

    def __init__(self, columns: List[str], history: np.ndarray, summary: Dict[str, Any]) -> None:
        self.columns = list(columns)
        self.history = history
        self.summary = summary
        col = {c: i for i, c in enumerate(self.columns)}
        self.t_s: np.ndarray = history[:, col["t_s"]]
        wheels = sum(1 for c in self.columns if c.startswith("x_m_"))

        def per_wheel(prefix: str) -> np.ndarray:
            idx = [col[f"{prefix}_{w}"] for w in range(1, wheels + 1)]
            return np.ascontiguousarray(history[:, idx].T)

        self.x_m: np.ndarray = per_wheel("x_m")
        self.force_n: np.ndarray = per_wheel("force_n")
        self.wheel_z_m: np.ndarray = per_wheel("wheel_z_m")
        self.rail_z_m: np.ndarray = per_wheel("rail_z_m")
        seats = [(i, m) for i, m in ((i, _SEAT.match(c)) for i, c in enumerate(self.columns))
                 if m is not None]
        self.rail_seats: List[Tuple[int, int]] = [(int(m[1]), int(m[2])) for _, m in seats]
        self.rail_seat_force_n: np.ndarray = np.ascontiguousarray(
            history[:, [i for i, _ in seats]].T)

    @property
    def wheels(self) -> int:
        """Number of wheels."""
        return int(self.x_m.shape[0])

    def column(self, name: str) -> np.ndarray:
        """A column of ``history.csv`` by name, e.g. ``"force_n_1"``."""
        return self.history[:, self.columns.index(name)]

    def __repr__(self) -> str:
        s = self.summary
        peak = ", ".join(f"{f / 1e3:.1f}" for f in s["peak_contact_force_n"])
        return (f"SimulationResult({s['status']}, {self.t_s.size} samples to "
                f"{s['simulated_s']:.4g} s, {self.wheels} wheels, peak [kN] {peak})")


def simulate(scenario: Union[None, PathLike, Dict[str, Any]] = None, *,
             out: Optional[PathLike] = None, progress: bool = False,
             **overrides: Any) -> SimulationResult:
    """Run a vehicle-track simulation (``railmodal simulate``).

    ``scenario``: a dict like :func:`default_scenario`'s, the path of a scenario TOML file,
    or ``None`` for the built-in benchmark. ``overrides`` are the CLI flags with ``_`` for
    ``-``, applied by the CLI's own code: ``model`` (``"modal"``/``"fe"``), ``speed_kmh``
    (km/h), ``vehicle`` (``"wheelset"``/``"bogie"``/``"car"``), ``contact`` (``"hertz"``, a
    table path or a :class:`ContactTable`), ``hertz_constant`` (N/m^1.5), ``flat``
    (``"none"``/``"fresh"``/``"rounded"``), ``flat_length_m``, ``flat_depth_m``,
    ``flat_position_m`` (track x of the flat's centre, alpha = 0), ``flat_wheels``
    (``"first"``/``"all"``), ``corrugation_wavelength_m``, ``corrugation_amplitude_m`` (peak
    to peak), ``corrugation_from_m``, ``corrugation_to_m``, ``rail_modes``,
    ``sleeper_modes``, ``start_m``, ``to_m`` or ``duration_s`` (s), ``output_rate_hz`` (Hz),
    ``integrator`` (``"tsit5"``/``"rk4"``), ``step_s`` (s). ``None`` leaves a key as it is.
    The values go to the CLI's parser as command-line words (``rail_modes=60`` is
    ``--rail-modes=60``, a string passes through unchanged), so whatever value a flag of
    ``railmodal simulate`` accepts is accepted here, and a bad one gets its message.

    Writes no files unless ``out`` is given (then ``history.csv``, ``summary.json`` and the
    plots go there, as the CLI writes them). Releases the GIL; Ctrl-C stops the run at the
    next output sample (``KeyboardInterrupt``). A run whose integration fails raises
    :class:`SimulationError` with the message; its ``result`` attribute holds the history up
    to the failure (with ``out``: the files do).
    """
    columns, history, summary = _native.simulate(
        _scenario_arg(scenario), _flags(overrides),
        None if out is None else os.fspath(out), progress)
    result = SimulationResult(columns, history, summary)
    if summary.get("status") == "diverged":
        error = SimulationError(summary.get("message") or "the integration failed")
        error.result = result  # type: ignore[attr-defined]
        raise error
    return result


# ---------------------------------------------------------------------------------------------
# Receptances


class Receptance(NamedTuple):
    """A point receptance: ``f_hz`` (Hz) and ``h_m_per_n`` (complex, m/N: the rail's
    displacement per unit force at the same point, z up)."""

    f_hz: np.ndarray
    h_m_per_n: np.ndarray

    @property
    def abs_m_per_n(self) -> np.ndarray:
        """|H| (m/N)."""
        return np.asarray(np.abs(self.h_m_per_n))

    @property
    def phase_rad(self) -> np.ndarray:
        """arg H in (-pi, pi] (rad)."""
        return np.angle(self.h_m_per_n)


def frf(scenario: Union[None, PathLike, Dict[str, Any]] = None, *,
        x_m: Optional[float] = None, f_hz: Optional[ArrayLike] = None,
        fmin_hz: float = 0.0, fmax_hz: float = 3000.0, df_hz: float = 1.0,
        method: str = "modal", rail_modes: Union[None, int, str] = None,
        elements_per_bay: int = 16, rail: int = 0) -> Receptance:
    """The track's point receptance H(f) at rail point ``x_m`` (``railmodal frf``).

    ``scenario``: as for :func:`simulate` (its ``track`` is used). ``x_m``: rail point (m
    from the rail's start; default the middle of the middle bay). Frequencies: the array
    ``f_hz`` (Hz), or the CLI's grid ``fmin_hz`` + i ``df_hz`` up to ``fmax_hz``.
    ``method``: ``"modal"`` (the paper's substructuring, eqs. 11-17) or ``"fe"`` (the FE
    reference, ``elements_per_bay`` Timoshenko elements per bay). ``rail_modes`` overrides
    the scenario's elastic modes per rail: any value the CLI's ``--rail-modes`` accepts (a
    count, as an int or a string), checked by the CLI's own parser. ``rail``: 0 (right) or 1 (left). Releases the GIL; Ctrl-C stops an FE
    sweep at the next frequency.
    """
    f = None if f_hz is None else np.ascontiguousarray(_f64(f_hz)).ravel()
    modes = None if rail_modes is None else _word("rail_modes", rail_modes)
    freqs, h = _native.frf(_scenario_arg(scenario), None if x_m is None else float(x_m), f,
                           float(fmin_hz), float(fmax_hz), float(df_hz), method, modes,
                           _required_count("elements_per_bay", elements_per_bay,
                                           "--elements-per-bay"),
                           _required_count("rail", rail))
    if f_hz is not None:
        shape = np.shape(f_hz)
        freqs, h = freqs.reshape(shape), h.reshape(shape)
    return Receptance(freqs, h)
