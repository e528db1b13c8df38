"""Receptances from Python equal `railmodal frf`'s frf.csv, bit for bit."""

import csv

import numpy as np

import railmodal
from conftest import bits_equal


def read_frf(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["f_hz", "re_m_per_n", "im_m_per_n", "abs_m_per_n", "phase_rad"]
    v = np.array([[float(x) for x in row] for row in rows[1:]])
    return v[:, 0], v[:, 1] + 1j * v[:, 2]


def test_modal_and_fe_receptances_equal_the_cli(tmp_path, run_tool):
    for method, grid, extra in [("modal", ("0", "600", "5"), ["--rail-modes", "30"]),
                                ("fe", ("100", "400", "100"), [])]:
        out = tmp_path / method
        run_tool("railmodal", "frf", "--x-m", "16.5", "--fmin-hz", grid[0], "--fmax-hz",
                 grid[1], "--df-hz", grid[2], "--method", method, "--out", out, "--quiet",
                 *extra)
        f, h = read_frf(out / "frf.csv")
        modes = 30 if extra else None
        r = railmodal.frf(x_m=16.5, fmin_hz=float(grid[0]), fmax_hz=float(grid[1]),
                          df_hz=float(grid[2]), method=method, rail_modes=modes)
        assert bits_equal(r.f_hz, f), method
        assert bits_equal(r.h_m_per_n, h), method
        # Any frequencies: the same values where they coincide with the grid.
        g = railmodal.frf(x_m=16.5, f_hz=r.f_hz[::2].reshape(-1, 1), method=method,
                          rail_modes=modes)
        assert g.h_m_per_n.shape == (r.f_hz[::2].size, 1)
        assert bits_equal(g.h_m_per_n.ravel(), r.h_m_per_n[::2]), method
    # Below the first resonance the rail moves down under a downward... z up: H(0) < 0 is
    # not the convention here; H is displacement per force in the same direction.
    assert r.abs_m_per_n.min() > 0
