"""One contact case from Python: Hertz for the round wheel, the CLI's numbers exactly, and a
pressure field that carries the load."""

import json
import math

import numpy as np
import pytest

import railmodal

ROUND = {"flat": "none"}


def test_solve_contact_on_the_round_wheel_matches_closed_form_hertz_within_1pct():
    load = 100e3
    r = railmodal.solve_contact(ROUND, angle_rad=0.0, load_n=load)
    h = railmodal.hertz(load)
    p, x, y = r["pressure_pa"], r["x_m"], r["y_m"]
    assert p.shape == (y.size, x.size)
    dx, dy = r["cell_size_m"]
    # The field carries the load and puts its centre where the solver says.
    assert p.sum() * dx * dy == pytest.approx(load, rel=1e-8)
    assert (p.sum(axis=0) @ x) / p.sum() == pytest.approx(r["pressure_centre_x_m"], abs=1e-9)
    # Hertz: approach, peak pressure, semi-axes (from the area and the extents' ratio), and
    # the ellipsoidal distribution p0 sqrt(1 - x^2/a^2 - y^2/b^2) cell by cell.
    a, b, p0 = h["semi_axis_x_m"], h["semi_axis_y_m"], h["max_pressure_pa"]
    assert r["elastic_approach_m"] == pytest.approx(h["approach_m"], rel=0.01)
    assert r["max_pressure_pa"] == pytest.approx(p0, rel=0.01)
    assert r["contact_area_m2"] == pytest.approx(math.pi * a * b, rel=0.03)
    xx, yy = np.meshgrid(x, y)
    hertz_p = p0 * np.sqrt(np.clip(1 - (xx / a) ** 2 - (yy / b) ** 2, 0, None))
    assert np.abs(p - hertz_p).max() < 0.05 * p0
    assert np.sqrt(np.mean((p - hertz_p) ** 2)) < 0.01 * p0
    assert abs(r["pressure_centre_x_m"]) < 1e-3 * a


def test_solve_contact_gives_exactly_what_the_cli_prints(run_tool):
    cli = json.loads(run_tool("contact-precompute", "--flat-length-m", "0.06", "solve",
                              "--angle-deg", "1.5", "--load-n", "80000", "--json"))
    r = railmodal.solve_contact({"flat_length_m": 0.06}, angle_rad=math.radians(1.5),
                                load_n=80e3)
    field = {k: r.pop(k) for k in ("pressure_pa", "x_m", "y_m")}
    assert r == cli
    assert field["pressure_pa"].size == r["cells"]
    # The qp solver and a fixed mesh go through too.
    q = railmodal.solve_contact(ROUND, angle_rad=0.0, load_n=50e3, solver="qp",
                                cell_size_m=1e-3)
    assert q["solver"] == "qp" and q["cell_size_m"] == [1e-3, 1e-3]
