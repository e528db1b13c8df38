"""The type stubs agree with the installed extension, and the package and its worked example
type-check: what an editor or mypy would tell a user.

* ``stubtest``: every name, signature and default of ``_native.pyi`` matches the compiled
  module ``railmodal._native`` (a renamed argument or a new function without a stub fails).
* ``mypy --strict`` on the package (its inline annotations against the stubs) and on
  ``examples/worked_example.py`` (the calls a user makes).
"""

import pathlib
import subprocess
import sys

import pytest

pytest.importorskip("mypy", reason="mypy is installed by scripts/test.sh")

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "worked_example.py"


def run(tmp_path, *args):
    """`python -m ARGS` in a scratch folder (mypy's cache goes there)."""
    done = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          cwd=tmp_path)
    assert done.returncode == 0, f"{' '.join(args)}:\n{done.stdout}\n{done.stderr}"


def test_the_stubs_match_the_compiled_extension(tmp_path):
    run(tmp_path, "mypy.stubtest", "railmodal._native")


def test_the_package_and_the_worked_example_type_check_strictly(tmp_path):
    run(tmp_path, "mypy", "--strict", "-p", "railmodal")
    run(tmp_path, "mypy", "--strict", str(EXAMPLE))
