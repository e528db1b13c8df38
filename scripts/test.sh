#!/usr/bin/env bash
# The project's test command (README, CI): numpy for the .npy export check, then every test.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check --root-user-action=ignore numpy
cargo test --workspace
