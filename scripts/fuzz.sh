#!/usr/bin/env bash
# The long fuzz run of the decoders of untrusted input (tables, checkpoints, part files,
# scenarios): raw, "valid CRC, hostile payload" and hostile-value mutations; none may panic.
# The default suite runs a short proptest of the same cases (tests/tests/fuzz.rs).
#
#   scripts/fuzz.sh [CASES [SEED]]     # default 1000000 cases over the four decoders
set -euo pipefail
cd "$(dirname "$0")/.."
export FUZZ_CASES="${1:-1000000}" FUZZ_SEED="${2:-24301}"
# The test profile is optimised in this workspace (Cargo.toml) and keeps debug assertions and
# overflow checks on, which a fuzz run wants.
cargo test -p railmodal-e2e --test fuzz -- --ignored --nocapture long_fuzz_run
