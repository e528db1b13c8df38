"""Shared fixtures: the workspace's command-line tools (for the bit-identical comparisons)
and a small contact table written by ``contact-precompute``.

The tools are the ones ``cargo test --workspace`` builds (scripts/test.sh runs it first), so
finding them costs no build; ``RAILMODAL_BIN_DIR`` names a folder holding them instead (a
cargo profile folder such as ``target/debug``: the examples are looked for in its
``examples/`` too).
"""

import json
import math
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]

#: The small table: a 60 mm fresh flat over -4..4 deg by 1 deg x 3 loads (27 cases).
SMALL_TABLE_FLAGS = ["--flat", "fresh", "--flat-length-m", "0.06"]
SMALL_TABLE_SWEEP = ["--angles-deg", "-5:1:5", "--loads-n", "20000,60000,120000"]


def _cargo_executables():
    """{name: path} of the workspace's bins and examples, from cargo: the units of
    scripts/test.sh's `cargo test`, so a no-op after it."""
    # The features of scripts/test.sh's `cargo test`, so that it has nothing to rebuild.
    cmd = ["cargo", "test", "--workspace", "--features", "railmodal-python/python", "--no-run",
           "--message-format=json-render-diagnostics"]
    done = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    found = {}
    for line in done.stdout.splitlines():
        try:
            msg = json.loads(line)
        except ValueError:
            continue
        exe = msg.get("executable") if msg.get("reason") == "compiler-artifact" else None
        if exe:
            found[pathlib.Path(exe).name] = exe
    return found


@pytest.fixture(scope="session")
def exe():
    """exe("railmodal") -> path of that tool."""
    bin_dir = os.environ.get("RAILMODAL_BIN_DIR")
    found = {} if bin_dir else _cargo_executables()

    def path(name):
        if bin_dir:
            candidates = [os.path.join(bin_dir, name), os.path.join(bin_dir, "examples", name)]
            p = next((c for c in candidates if os.path.exists(c)), None)
        else:
            p = found.get(name)
        if not p or not os.path.exists(p):
            pytest.fail(f"{name} not found (built by `cargo test --workspace`)")
        return p

    return path


@pytest.fixture(scope="session")
def run_tool(exe):
    """run_tool("railmodal", *args) -> stdout; fails the test on a non-zero exit."""

    def run(name, *args):
        done = subprocess.run([exe(name), *map(str, args)], capture_output=True, text=True)
        assert done.returncode == 0, f"{name} {' '.join(map(str, args))}:\n{done.stderr}"
        return done.stdout

    return run


@pytest.fixture(scope="session")
def small_table_path(tmp_path_factory, run_tool):
    """A table written by `contact-precompute sweep` (60 mm fresh flat, 11 angles x 3 loads)."""
    path = tmp_path_factory.mktemp("table") / "small.rmct"
    run_tool("contact-precompute", *SMALL_TABLE_FLAGS, "sweep", *SMALL_TABLE_SWEEP,
             "--out", path, "--quiet")
    return path


def bits_equal(a, b):
    """Same dtype, shape and bytes (so NaNs and signed zeros count too)."""
    import numpy as np

    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def deg(x):
    return math.radians(x)
