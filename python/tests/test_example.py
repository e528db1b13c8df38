"""The worked example of python/README.md runs as a script and writes its plots."""

import os
import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "worked_example.py"


def test_the_worked_example_runs_and_writes_its_table_and_plots(tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(EXAMPLE), "--out", str(tmp_path)],
                          capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr
    print(done.stdout)
    for name in ("flat60.rmct", "gamma.png", "force.png"):
        assert (tmp_path / name).stat().st_size > 1000, name
    assert "100 km/h: peak" in done.stdout
