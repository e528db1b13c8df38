#!/usr/bin/env bash
# Kill a small sweep at random moments with SIGKILL, SIGINT and SIGTERM (in turn), resume it
# with --resume (every other resume is killed again), and check that every table comes out
# byte-identical to the uninterrupted sweep's and that nothing is left behind. The default
# suite runs 6 rounds (tests/tests/kill_resume.rs); this runs many more.
#
#   scripts/kill-resume.sh [ROUNDS [SEED]]     # default 60 rounds, a random seed
set -euo pipefail
cd "$(dirname "$0")/.."
export KILL_ROUNDS="${1:-60}"
if [ -n "${2:-}" ]; then export KILL_SEED="$2"; fi
cargo test -p railmodal-e2e --test kill_resume -- --ignored --nocapture many_kills
