#!/usr/bin/env bash
# The project's test command (README, CI): every Rust test, then the Python package built once
# and its tests. numpy checks the .npy export; maturin, pytest and matplotlib serve the package.
set -euo pipefail
cd "$(dirname "$0")/.."
pip=(python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore)
"${pip[@]}" numpy "maturin>=1.9.4,<2" pytest matplotlib
cargo test --workspace
# `pip install ./python` builds the extension in release; here it is built in cargo's dev
# profile (optimised, see Cargo.toml), which reuses what `cargo test` just compiled: only the
# bindings and pyo3 are new. The tests compare with the CLI tools that `cargo test` built.
MATURIN_PEP517_ARGS="--profile dev" "${pip[@]}" --no-build-isolation --force-reinstall --no-deps ./python
python3 -m pytest python/tests -q
