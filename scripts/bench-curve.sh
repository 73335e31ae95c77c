#!/usr/bin/env bash
# Speed against error end to end at 1080p (issue 13): one point per strategy
# and budget that a pipeline can choose, on the inputs of
# scripts/bench-inputs.sh (the HDR10 clip pq1080.mkv, 150 frames, and the
# tunnel as 150 OpenEXR ZIP frames).
#   - speed: `adaptone run` to `kind: null`, hyperfine median of RUNS (wall;
#     CPU = user + system; the reference runs are timed once);
#   - error: the same run writing lossless x264 (every code kept), compared
#     frame by frame with the `kernel.mode=reference` run (the f64 model,
#     reference decode and statistic) by `adaptone trace diff
#     --golden-frames/--new-frames`; the reference run also takes every
#     pixel into the statistic (`model.stat_stride=1`, where the pipelines
#     say 2), so the error includes the decimated statistic's: ΔE₀₀ of the decoded 8-bit output, the
#     mean of per-frame means, the largest per-frame p99 and max, and how
#     many frames miss the kernels' budget (mean 0.3, p99 1, max 2).
#
#   scripts/bench-curve.sh [WORKDIR]     (default: target/bench-e2e)
#   RUNS=N (default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work=${1:-target/bench-e2e}
RUNS=${RUNS:-3}
SKIP_4K=1 scripts/bench-inputs.sh "$work"
A=$root/target/release/adaptone
P=$root/pipelines
work=$(cd "$work" && pwd)
mkdir -p "$work/curve"
cd "$work/curve"
lossless="{kind: video, path: OUT, lossless: true, preset: ultrafast}"
video="$A run -q $P/hdr10-to-sdr.yaml --set plot=null --set input.path=$work/pq1080.mkv"
exr="$A run -q $P/exr-sequence.yaml --set plot=null --set input.path=$work/exr-zip/frame_%04d.exr --set input.timestamps=$work/exr-zip/timestamps.csv"
# name | source | --set of the strategy ("" = the default, auto 0.5)
points=(
  "video-reference|video|kernel.mode=reference --set model.stat_stride=1"
  "video-auto-0.5|video|"
  "video-auto-0.5-stride1|video|model.stat_stride=1"
  "video-auto-5|video|kernel.max_delta_e=5"
  "exr-reference|exr|kernel.mode=reference --set model.stat_stride=1"
  "exr-simd|exr|kernel.mode=simd"
  "exr-lut|exr|kernel.mode=lut"
  "exr-auto-0.25|exr|kernel.max_delta_e=0.25"
  "exr-auto-0.5|exr|"
  "exr-auto-0.5-stride1|exr|model.stat_stride=1"
  "exr-auto-2|exr|kernel.max_delta_e=2"
  "exr-auto-5|exr|kernel.max_delta_e=5"
)
hf=()
ref=()
for p in "${points[@]}"; do
  IFS='|' read -r name src set <<<"$p"
  cmd=${!src}
  [ -n "$set" ] && cmd="$cmd --set $set"
  # The error run: lossless output and the trace (once; kept between runs).
  if [ ! -f "$name.mkv" ]; then
    echo "bench-curve: $name → $name.mkv"
    eval "$cmd --set trace=$PWD/$name.csv --set 'output=${lossless/OUT/$PWD/$name.mkv}'"
  fi
  # The reference runs (≈ 1.5 min each) are timed once, the others RUNS times.
  case $name in
    *-reference) ref+=(-n "$name" "$cmd --set trace=null --set 'output={kind: null}'") ;;
    *) hf+=(-n "$name" "$cmd --set trace=null --set 'output={kind: null}'") ;;
  esac
done
hyperfine -N --runs 1 --export-json speed-ref.json "${ref[@]}" >/dev/null
hyperfine -N --warmup 1 --runs "$RUNS" --export-json speed.json "${hf[@]}" >/dev/null
for p in "${points[@]}"; do
  IFS='|' read -r name src set <<<"$p"
  "$A" trace diff "$src-reference.csv" "$name.csv" --golden-frames "$src-reference.mkv" \
    --new-frames "$name.mkv" > "$name.diff" 2>&1 || true
done
/usr/bin/python3 - "${points[@]}" <<'PY'
import json, re, sys
runs = {r["command"]: r for f in ("speed-ref.json", "speed.json") for r in json.load(open(f))["results"]}
print("\n## bench-curve: 1080p end to end (wall: median of %d runs, the reference runs once); error against the reference run" % len(runs["video-auto-0.5"]["times"]))
print("\n| input | strategy (`--set`) | kernel (trace) | wall s | fps | CPU-ms/frame | ΔE₀₀ mean of means | largest frame p99 | largest max | frames over budget |")
print("|---|---|---|---|---|---|---|---|---|---|")
for p in sys.argv[1:]:
    name, src, st = p.split("|")
    r = runs[name]
    kernels = sorted({l.split(",")[17] for l in open(name + ".csv").read().splitlines()[1:]})
    d = open(name + ".diff").read()
    m = re.search(r"mean of per-frame means: ([0-9.]+); largest per-frame p99: ([0-9.]+); frames outside the limits: (\d+)", d)
    w = re.search(r"worst frame \d+ \(t = [^)]*\): mean [0-9.]+, p99 [0-9.]+, max ([0-9.]+)", d)
    n = 150
    err = (m.group(1), m.group(2), w.group(1), m.group(3)) if m and w else ("?",) * 4
    print("| %s | %s | %s | %.2f | %.1f | %.0f | %s | %s | %s | %s |" % (
        "HDR10 HEVC" if src == "video" else "EXR ZIP", st or "default (auto 0.5)", "/".join(kernels),
        r["median"], n / r["median"], 1000 * (r["user"] + r["system"]) / n, *err))
PY
