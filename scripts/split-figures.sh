#!/usr/bin/env bash
# The figures of docs/SCALE.md: a split run against a single run on this
# machine, on a generated 4K HDR10 clip (x265 10-bit PQ, a keyframe every
# second, AAC sound) tone-mapped to SDR H.264 (crf 18, preset medium).
#
#   scripts/split-figures.sh [FRAMES] [SIZE]     (default 48 frames, 3840x2160)
#
# Prints: the single run's time, the plan pass's, render --all with 1 and 2
# local jobs, the join's, per frame; whether the traces are identical; and
# ΔE00 of the split (lossy) output against the single run's decode (slow at
# 4K: about 3 min a comparison; SKIP_DE=1 leaves it out).
# Uses target/release (built if missing). Needs the ffmpeg CLI.
set -euo pipefail
cd "$(dirname "$0")/.."
FRAMES=${1:-48}
SIZE=${2:-3840x2160}
cargo build --release -j 1 --quiet --bin adaptone --example video_delta_e
A=$PWD/target/release/adaptone
DE=$PWD/target/release/examples/video_delta_e
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T"
ffmpeg -loglevel error -f lavfi -i "testsrc2=size=$SIZE:rate=24000/1001" \
  -f lavfi -i "sine=frequency=440:sample_rate=48000" -frames:v "$FRAMES" -t 10 \
  -c:v libx265 -preset ultrafast -pix_fmt yuv420p10le \
  -x265-params "log-level=error:keyint=24:min-keyint=24:colorprim=bt2020:transfer=smpte2084:colormatrix=bt2020nc" \
  -c:a aac in.mkv
cat > p.yaml <<'EOF'
input:
  kind: video
  path: in.mkv
model:
  init: steady
display:
  peak: 100
output:
  kind: video
  path: single.mkv
  codec: libx264
  crf: 18
  preset: medium
trace: single.csv
EOF
t() { local s; s=$(date +%s.%N); "$@" >/dev/null 2>&1; echo "$(date +%s.%N) - $s" | bc; }
per() { echo "scale=1; 1000 * $1 / $FRAMES" | bc; }
run=$(t "$A" run p.yaml)
plan=$(t "$A" plan p.yaml --set output.path=split.mkv --set trace=split.csv --chunks 2 -o plan1)
r1=$(t "$A" render plan1 --all --jobs 1)
j1=$(t "$A" join plan1)
cmp -s single.csv split.csv && same=identical || same=DIFFERENT
"$A" plan p.yaml --set output.path=split2.mkv --set trace=split2.csv --chunks 2 -o plan2 >/dev/null
r2=$(t "$A" render plan2 --all --jobs 2 --workers 1)
"$A" join plan2 >/dev/null 2>&1
cmp -s single.csv split2.csv && same2=identical || same2=DIFFERENT
if [ "${SKIP_DE:-0}" = 1 ]; then
  de="(skipped, SKIP_DE=1)"; de0=$de; de1=$de
else
  de=$("$DE" single.mkv split.mkv)
  # The scale of the coding error itself: the single run against its lossless twin.
  "$A" run p.yaml --set output.path=lossless.mkv --set output.lossless=true --set trace=lossless.csv >/dev/null 2>&1
  de0=$("$DE" lossless.mkv single.mkv)
  de1=$("$DE" lossless.mkv split.mkv)
fi
echo "input: $FRAMES frames $SIZE HDR10 (HEVC 10-bit), 2 chunks, $(nproc) cores"
printf '%-34s %8.2f s  %7s ms/frame\n' "single run (adaptone run)" "$run" "$(per "$run")"
printf '%-34s %8.2f s  %7s ms/frame  (%.1fx cheaper than the run)\n' "plan pass" "$plan" "$(per "$plan")" "$(echo "$run / $plan" | bc -l)"
printf '%-34s %8.2f s  %7s ms/frame\n' "render --all --jobs 1" "$r1" "$(per "$r1")"
printf '%-34s %8.2f s  %7s ms/frame\n' "render --all --jobs 2 --workers 1" "$r2" "$(per "$r2")"
printf '%-34s %8.2f s  %7s ms/frame\n' "join (stream copy + sound)" "$j1" "$(per "$j1")"
echo "traces: jobs 1 $same, jobs 2 $same2 (against the single run's)"
echo "lossy split vs single (x264 crf 18):    $de"
echo "coding error, single vs lossless:       $de0"
echo "coding error, split vs lossless:        $de1"
