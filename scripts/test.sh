#!/usr/bin/env bash
# Runs the whole test suite. Installs missing system packages first
# (scripts/setup.sh --cli, idempotent: the real-files tests make their
# inputs with the ffmpeg, x265 and mkvmerge CLIs).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh --cli
cargo test --locked "$@"
