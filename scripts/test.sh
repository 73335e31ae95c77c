#!/usr/bin/env bash
# Runs the whole test suite. Installs missing system packages first
# (scripts/setup.sh, idempotent).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --locked "$@"
