#!/usr/bin/env bash
# SIGKILL and SIGTERM at random moments (seeded), 50 trials per output kind
# (.mkv and a PNG sequence, 64×36, 60 frames, with a trace): the final name
# is absent or complete (probed: every frame), never half-written; after
# SIGTERM the exit is 0 exactly when the output is complete, else 130.
# The test suite runs the same loop with 10 trials (tests/faults.rs).
#
#   scripts/kill-trials.sh [TRIALS]        (default 50; about 80 s on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
ADAPTONE_KILL_TRIALS="${1:-50}" cargo test -q --test faults sig -- --nocapture --test-threads=1 2>&1 |
    grep -E "^SIG|test result|panicked"
