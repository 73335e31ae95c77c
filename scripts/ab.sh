#!/usr/bin/env bash
# Alternated A/B timing of two commands: A, B, A, B, … N times each, then the
# median and minimum wall time and CPU time (user + sys) of each.
#
#   scripts/ab.sh N 'command A' 'command B'
#
# hyperfine runs all of one command's runs before the other's, so on a shared
# VM a drift of the machine (±10–25 % between minutes here) lands on one side;
# alternating puts it on both. Each command runs through `bash -c` (quote
# `--set` values as in a shell) with its output discarded. Needs GNU time
# (/usr/bin/time, Debian's `time` package).
set -euo pipefail
if [ $# -ne 3 ] || ! [ "$1" -ge 1 ] 2>/dev/null; then
  echo "usage: $0 N 'command A' 'command B'" >&2
  exit 2
fi
if [ ! -x /usr/bin/time ]; then
  echo "$0: needs GNU time at /usr/bin/time (apt-get install time)" >&2
  exit 2
fi
n=$1
cmds=("$2" "$3")
t=$(mktemp)
trap 'rm -f "$t"' EXIT
rows=()
for _ in $(seq "$n"); do
  for k in 0 1; do
    if ! /usr/bin/time -f "%e %U %S" -o "$t" bash -c "${cmds[$k]}" >/dev/null 2>&1; then
      echo "$0: command $([ $k = 0 ] && echo A || echo B) failed: ${cmds[$k]}" >&2
      exit 1
    fi
    rows+=("$k $(tail -1 "$t")")
  done
done
printf '%s\n' "${rows[@]}" | python3 -c '
import statistics as st, sys
runs = {0: [], 1: []}
for line in sys.stdin:
    k, wall, user, sys_ = line.split()
    runs[int(k)].append((float(wall), float(user) + float(sys_)))
for k, name in ((0, "A"), (1, "B")):
    wall = [w for w, _ in runs[k]]
    cpu = [c for _, c in runs[k]]
    print(f"{name}: wall median {st.median(wall):.3f} s (min {min(wall):.3f}), "
          f"CPU median {st.median(cpu):.2f} s (min {min(cpu):.2f}), {len(wall)} runs")
a, b = (st.median([c for _, c in runs[k]]) for k in (0, 1))
if a > 0:
    print(f"B/A CPU: {b / a:.3f}")
'
