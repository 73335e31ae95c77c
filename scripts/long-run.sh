#!/usr/bin/env bash
# A long synthetic run (default 100 000 frames at 64×36, 25 fps, to
# `kind: null` with a trace): samples the process's VmRSS (/proc/PID/status)
# against the trace rows written so far, prints the peak RSS over the first
# and the last 1 000 frames, and checks that the trace has every row, in order.
#
#   scripts/long-run.sh [FRAMES] [BINARY]   (default 100000, target/debug/adaptone)
set -euo pipefail
cd "$(dirname "$0")/.."
frames="${1:-100000}"
bin="${2:-target/debug/adaptone}"
[ -x "$bin" ] || cargo build -q
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
cat >"$dir/p.yaml" <<YAML
input: {kind: synthetic, scene: tunnel, width: 64, height: 36, fps: 25, duration_s: $(echo "$frames / 25" | bc -l)}
output: {kind: null}
workers: 1
trace: $dir/t.csv
YAML
start=$(date +%s.%N)
"$bin" run --quiet "$dir/p.yaml" &
pid=$!
tmp="$dir/.t.csv.tmp-$pid"
: >"$dir/samples"
while kill -0 "$pid" 2>/dev/null; do
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
    bytes=$(stat -c %s "$tmp" 2>/dev/null || echo 0)
    [ -n "$rss" ] && echo "$bytes $rss" >>"$dir/samples"
    sleep 0.05
done
wait "$pid"
secs=$(echo "$(date +%s.%N) - $start" | bc)
rows=$(($(wc -l <"$dir/t.csv") - 1))
size=$(stat -c %s "$dir/t.csv")
awk -v f="$frames" -v size="$size" -v rows="$rows" '
    { r = $1 / (size / (rows + 1)); if (r < 1000 && $2 > a) a = $2; if (r >= f - 1000 && $2 > b) b = $2; if ($2 > m) m = $2 }
    END { printf "VmRSS peak: first 1000 frames %d KiB, last 1000 frames %d KiB, whole run %d KiB\n", a, b, m }' "$dir/samples"
awk -F, 'NR > 1 && $1 != NR - 2 { print "row " NR - 2 " is frame " $1; bad = 1; exit } END { exit bad }' "$dir/t.csv"
echo "$frames frames in $secs s; trace rows: $rows (every frame, in order)"
[ "$rows" -eq "$frames" ]
