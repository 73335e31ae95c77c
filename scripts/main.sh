#!/usr/bin/env bash
# Runs the main job on the built-in default: walking out of a tunnel,
# rendered as an adapting eye would see it → out/tunnel.mp4 + out/tunnel.trace.csv.
# Installs missing system packages first (scripts/setup.sh, idempotent).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo build --release --locked
exec target/release/adaptone run pipelines/tunnel.yaml "$@"
