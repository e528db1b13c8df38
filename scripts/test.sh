#!/usr/bin/env bash
# The project's test command (README, CI): every Rust test, then the Python package's tests.
# numpy checks the .npy export; maturin (for `pip install ./python`), pytest and matplotlib
# serve the package.
set -euo pipefail
cd "$(dirname "$0")/.."
# The Python packages go into a venv in the target folder, never into the user's Python (a
# PEP 668 system Python refuses pip, and the user's environment stays as it was). The venv's
# bin folder comes first on PATH, so `python3` below and in the tests is the venv's.
target=$(cargo metadata --format-version 1 --no-deps \
    | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
venv="$target/test-venv"
if [ ! -x "$venv/bin/python3" ]; then
    mkdir -p "$target"
    python3 -m venv "$venv" || {
        echo "scripts/test.sh: python3 -m venv failed; install Python's venv module" \
            "(Debian/Ubuntu: apt install python3-venv)" >&2
        exit 1
    }
fi
export PATH="$venv/bin:$PATH"
pip=(python3 -m pip install --quiet --disable-pip-version-check)
"${pip[@]}" numpy "maturin>=1.9.4,<2" pytest matplotlib

# One cargo feature set for the whole run: the workspace's, with the bindings on. Cargo picks
# the dependencies' features from the packages it builds, so `pip install ./python` (maturin:
# `cargo rustc -p railmodal-python`, no dev-dependencies) would compile the whole dependency
# stack a second time (syn, zerocopy, approx, ... differ). Instead the extension is built by
# cargo here with the features of `cargo test`, which then reuses every dependency: only pyo3,
# numpy and the bindings are new. (The feature only turns on optional dependencies of
# railmodal-python, which no test target builds, so `cargo test` needs no Python.)
# PYO3_BUILD_EXTENSION_MODULE=1 is what maturin sets: an extension does not link libpython.
export PYO3_BUILD_EXTENSION_MODULE=1
PYO3_PYTHON="${PYO3_PYTHON:-$(python3 -c 'import sys; print(sys.executable)')}"
export PYO3_PYTHON
ws=(--workspace --features railmodal-python/python)
cargo test "${ws[@]}"
# The same unit graph as `cargo test` (--tests/--examples keep the dev-dependencies' features);
# all of it is built already but the cdylib.
cargo build "${ws[@]}" --lib --bins --tests --examples

# The package as maturin lays it out (python/railmodal + the extension _native), assembled in
# the target folder so that the source tree stays clean.
pkg="$target/python-package"
rm -rf "$pkg" && mkdir -p "$pkg"
cp -R python/railmodal "$pkg/"
cp "$target/debug/lib_native.so" "$pkg/railmodal/_native.abi3.so"
# The tests compare with the command-line tools that `cargo test` built (RAILMODAL_BIN_DIR:
# python/tests/conftest.py).
PYTHONPATH="$pkg${PYTHONPATH:+:$PYTHONPATH}" RAILMODAL_BIN_DIR="$target/debug" \
    python3 -m pytest python/tests -q
