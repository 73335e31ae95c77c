#!/usr/bin/env bash
# Runs one AFL++ target for a bounded time and prints its figures.
#
#   fuzz/run.sh TARGET [SECONDS]      # default 180 s
#
# Needs `cargo install cargo-afl` (builds AFL++ from source) and
# `cargo afl build --release` in fuzz/ first. Output in fuzz/out/TARGET/
# (not committed); crashes in fuzz/out/TARGET/default/crashes/.
set -euo pipefail
cd "$(dirname "$0")"
t=${1:?usage: run.sh TARGET [SECONDS]}
secs=${2:-180}
export AFL_SKIP_CPUFREQ=1 AFL_NO_UI=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1
export AFL_NO_AFFINITY=1 AFL_SHUFFLE_QUEUE=0
# Timeouts: 1 s per input (video: 2 s); hangs are kept in out/TARGET/default/hangs.
to=1000; [ "$t" = video ] && to=2000
rm -rf "out/$t"; mkdir -p out
cargo afl fuzz -i "corpus/$t" -o "out/$t" -V "$secs" -t "$to" -m 4096 -- "target/release/$t" \
  > "out-$t.log" 2>&1 || true
s="out/$t/default/fuzzer_stats"
for k in run_time execs_done execs_per_sec corpus_count bitmap_cvg edges_found total_edges saved_crashes saved_hangs; do
  printf '%s=%s ' "$k" "$(awk -F' *: *' -v k="$k" '$1==k {print $2}' "$s")"
done
echo
