#!/usr/bin/env bash
# Mesh-convergence studies of the contact solver (minutes with the dense QP); prints tables.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release -p contact-precompute --test convergence -- --ignored --nocapture --test-threads 1
