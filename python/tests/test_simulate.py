"""Simulations from Python equal `railmodal simulate` on the same scenario, bit for bit."""

import csv
import json
import time

import numpy as np
import pytest

import railmodal
from conftest import bits_equal

# 50 ms of the benchmark (Hertz, rounded flat) from x = 15.5 m: the flat at 16.25 m strikes.
SHORT = {"start_m": 15.5, "duration_s": 0.05}


def read_history(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in row] for row in rows[1:]])


def assert_same_run(result, cli_dir):
    columns, history = read_history(cli_dir / "history.csv")
    assert result.columns == columns
    assert bits_equal(result.history, history)
    summary = json.loads((cli_dir / "summary.json").read_text())
    for s in (summary, result.summary):
        s.pop("wall_time_s")
    assert result.summary == summary


def test_a_simulation_from_python_equals_the_cli_bit_for_bit(tmp_path, run_tool):
    cli = tmp_path / "cli"
    run_tool("railmodal", "simulate", "--out", cli, "--quiet", "--start-m", "15.5",
             "--duration-s", "0.05")
    t = time.perf_counter()
    r = railmodal.simulate(**SHORT)
    call_s = time.perf_counter() - t
    assert_same_run(r, cli)
    # The library call timed inside the call (what the overhead benchmark subtracts) is part
    # of it.
    assert 0.0 < railmodal._native._last_library_seconds() <= call_s
    assert r.summary["status"] == "finished"
    assert r.force_n.shape == (2, r.t_s.size) and r.t_s.size == 1001
    assert r.rail_seats == [(26, 1), (26, 2)]
    assert bits_equal(r.force_n[0], r.column("force_n_1"))
    assert r.summary["peak_contact_force_n"][0] == r.force_n[0].max()
    assert r.force_n[0].max() > 1.5 * r.summary["static_contact_force_n"][0], "an impact"
    # The same run written to a folder, as the CLI writes it.
    out = tmp_path / "py"
    railmodal.simulate(out=out, **SHORT)
    assert (out / "history.csv").read_bytes() == (cli / "history.csv").read_bytes()
    assert (out / "force_x.png").exists() or list(out.glob("*.png"))


def test_a_table_simulation_from_a_scenario_dict_equals_the_cli_on_its_toml(
        tmp_path, run_tool, small_table_path):
    scenario = railmodal.default_scenario()
    scenario["contact"]["model"] = str(small_table_path)
    scenario["irregularity"]["flat"].update(kind="fresh", length_m=0.06, depth_m=None)
    scenario["run"].update(speed_kmh=60.0, start_m=15.8, duration_s=0.04)
    scenario["output"]["plots"] = False
    toml = tmp_path / "scenario.toml"
    toml.write_text(railmodal.scenario_toml(scenario))
    cli = tmp_path / "cli"
    run_tool("railmodal", "simulate", toml, "--out", cli, "--quiet", "--vehicle", "bogie")
    r = railmodal.simulate(scenario, vehicle="bogie")
    assert_same_run(r, cli)
    assert r.wheels == 4
    # The dict, the TOML file and the resolved scenario are one scenario.
    assert railmodal.resolve_scenario(toml) == railmodal.resolve_scenario(scenario)
    assert railmodal.resolve_scenario(scenario, vehicle="bogie")["vehicle"]["kind"] == "bogie"


def test_the_default_scenario_is_the_built_in_benchmark():
    d = railmodal.default_scenario()
    assert d["track"]["sleepers"] == 51 and d["track"]["rail_modes"] == "auto"
    assert railmodal.resolve_scenario(d) == railmodal.resolve_scenario(None)
    # Overrides named like the CLI flags, with the CLI's rules (--to-m replaces a duration).
    d["run"]["duration_s"] = 0.5
    s = railmodal.resolve_scenario(d, to_m=20.0, speed_kmh=50)
    assert s["run"]["to_m"] == 20.0 and s["run"]["duration_s"] is None
    assert s["run"]["speed_kmh"] == 50.0
