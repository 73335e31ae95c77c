#!/usr/bin/env bash
# Do the criterion benches measure the code the binary ships?
#
#   scripts/check-codegen.sh
#
# Builds the release binary and the kernels bench, then compares the hot
# kernels' machine code in the two: instruction and gather counts of each
# runtime-dispatched variant (`objdump -d`). They differed once for the same
# source (issue 13, sixth session: the bench build had 64 masked gathers in
# `planar_avx512` that the binary never had), and criterion then reported a
# fifth more time than the pipeline spent. Exit 1 when a function differs.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v objdump >/dev/null || { echo "$0: needs objdump (apt-get install binutils)" >&2; exit 2; }
cargo build --release --quiet
bench=$(cargo bench --bench kernels --no-run 2>&1 | sed -n 's/.*Executable .*(\(.*\))$/\1/p' | tail -1)
[ -x "$bench" ] || { echo "$0: could not find the kernels bench binary" >&2; exit 2; }
bin=target/release/adaptone
# instructions and gathers of every function whose name contains $2, in $1
counts() {
  objdump -d --no-show-raw-insn "$1" | awk -v pat="$2" '
    /^[0-9a-f]+ <.*>:$/ { p = index($0, pat) > 0; next }
    p && /^$/ { p = 0 }
    p && /\t/ { n++; if ($0 ~ /gather/) g++ }
    END { printf "%d instructions, %d gathers", n, g }'
}
status=0
# Mangled-name fragments (module length + name): every instance of each
# generic variant is summed.
for f in 4fast13planar_avx512 4fast11planar_avx2 4fast10map_avx512 \
         3yuv11rows_avx512 3yuv9rows_avx2 3yuv16statistic_avx512 \
         6yuv42013linear_avx512 9statistic13linear_avx512; do
  a=$(counts "$bin" "$f")
  b=$(counts "$bench" "$f")
  if [ "$a" = "$b" ]; then
    echo "same      $f: $a"
  else
    echo "DIFFERENT $f: binary $a, bench $b"
    status=1
  fi
done
exit $status
