#!/usr/bin/env bash
# Runs `adaptone still` over every .exr under DIR (e.g. a copy of the OpenEXR
# project's sample suite, openexr-images) and prints a table: file, exit code,
# first line of the message (stderr, else stdout). Outputs go to OUTDIR
# (default: target/exr-suite), one PNG per input, named after its path.
#
#   scripts/exr-suite.sh DIR [OUTDIR]
#
# Uses the release build (built here if missing: cargo build --release).
# Set ADAPTONE=path to use another binary, EXR_SUITE_TIMEOUT=seconds (default 300).
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
dir=${1:?usage: scripts/exr-suite.sh DIR [OUTDIR]}
out=${2:-$root/target/exr-suite}
bin=${ADAPTONE:-$root/target/release/adaptone}
limit=${EXR_SUITE_TIMEOUT:-300}
if [ -z "${ADAPTONE:-}" ] && [ ! -x "$bin" ]; then
  cargo build --release --locked --bin adaptone || exit 1
fi
mkdir -p "$out"
printf '%-48s %4s  %s\n' file exit message
ok=0 fail=0
while IFS= read -r -d '' f; do
  rel=${f#"$dir"/}
  png=$out/$(printf '%s' "${rel%.exr}" | tr '/' '_').png
  log=$(mktemp)
  timeout "$limit" "$bin" still "$f" "$png" >"$log" 2>&1
  rc=$?
  # The first line that says something (warnings included), without ANSI colour.
  msg=$(sed -e 's/\x1b\[[0-9;]*m//g' "$log" | grep -v '^[[:space:]]*$' | head -n 1)
  rm -f "$log"
  printf '%-48s %4s  %s\n' "$rel" "$rc" "$msg"
  if [ "$rc" = 0 ]; then ok=$((ok + 1)); else fail=$((fail + 1)); fi
done < <(find "$dir" -type f -name '*.exr' -print0 | sort -z)
echo "ok: $ok, failed: $fail (outputs in $out)"
