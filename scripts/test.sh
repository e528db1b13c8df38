#!/usr/bin/env bash
# The project's test command (README, CI): the style guards (rustfmt, clippy, rustdoc), every
# Rust test, then the Python package's tests.
# numpy checks the .npy export; maturin (for `pip install ./python`), pytest and matplotlib
# serve the package; mypy checks its type stubs against the built extension.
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
"${pip[@]}" numpy "maturin>=1.9.4,<2" pytest matplotlib "mypy==2.5.0"

# One cargo feature set for the whole run: the workspace's, with the bindings on. (The feature
# only turns on optional dependencies of railmodal-python, which no test target builds, so
# `cargo test` needs no Python.) PYO3_BUILD_EXTENSION_MODULE=1 and PYO3_PYTHON (the venv's
# python3) are what maturin sets, so that `pip install ./python` below reuses pyo3's build.
export PYO3_BUILD_EXTENSION_MODULE=1
# A run from a clean clone gains nothing from incremental compilation, whose caches were a
# quarter of the target folder (11 of 39 GB); without them the build also needs less disk.
export CARGO_INCREMENTAL=0
PYO3_PYTHON="$(python3 -c 'import sys; print(sys.executable)')"
export PYO3_PYTHON

# The style guards first (a minute or two once built): formatting, clippy's lints as errors,
# and the documentation's links. rustup's default profile has rustfmt and clippy; a minimal
# one gets them here.
if ! cargo fmt --version >/dev/null 2>&1 || ! cargo clippy --version >/dev/null 2>&1; then
    rustup component add rustfmt clippy
fi
cargo fmt --all --check
# Every relative link and anchor of the README and docs/ resolves.
python3 scripts/check_doc_links.py
# No module cycles in any crate (issue 15: each crate's modules form a layered graph).
for src in */src; do python3 scripts/module_cycles.py "$src" >/dev/null || {
    python3 scripts/module_cycles.py --edges "$src"; exit 1; }; done
cargo clippy --workspace --features railmodal-python/python --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --features railmodal-python/python \
    --quiet

cargo test --workspace --features railmodal-python/python

# The Python package as a user installs it, `pip install ./python` (maturin), into the venv.
# It builds in this target folder with cargo's dev profile, and the workspace-hack crate gives
# it the dependency features of `cargo test`, so it compiles only what maturin's flags change
# (pyo3, numpy, the bindings and a few above them: about 2 min on 2 cores, against 8 without
# the shared features).
CARGO_TARGET_DIR="$target" MATURIN_PEP517_ARGS="--profile dev" \
    "${pip[@]}" --no-build-isolation ./python
# The tests compare with the command-line tools that `cargo test` built (RAILMODAL_BIN_DIR:
# python/tests/conftest.py). They run from python/tests, so that the installed package is
# the one imported, not the source folder python/railmodal.
RAILMODAL_BIN_DIR="$target/debug" python3 -m pytest python/tests -q
