#!/usr/bin/env bash
# End-to-end figures, measured side by side in one run on the same inputs:
# adaptone against the ffmpeg CLI (codec floor and zscale+tonemap=hable chain)
# and pfstmo_pattanaik00 (the peer implementation of the same model family).
#
#   scripts/bench-e2e.sh [WORKDIR]        (default: target/bench-e2e)
#
# Needs (installed here if missing): ffmpeg, hyperfine, pfstools, pfstmo.
# Inputs are generated in WORKDIR (never committed):
#   pq1080.mkv  150 frames 1920×1080 HDR10 (10-bit HEVC, PQ, BT.2020) from
#               ../shared/data/Tree.exr (or $ADAPTONE_DATA/Tree.exr; else the crop
#               tests/data/Tree_crop.exr) panned, light ramping over two decades
#   exr/        150 frames 1920×1080 of the built-in tunnel (OpenEXR half) + timestamps.csv
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work=${1:-target/bench-e2e}
mkdir -p "$work"
scripts/setup.sh --cli
need=()
command -v hyperfine >/dev/null || need+=(hyperfine)
command -v pfstmo_pattanaik00 >/dev/null || need+=(pfstools pfstmo)
if [ ${#need[@]} -gt 0 ]; then
  echo "bench-e2e: installing ${need[*]}"
  SUDO=""; [ "$(id -u)" != 0 ] && SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
cargo build --release --locked --bin adaptone --example hdr10_clip
A=$root/target/release/adaptone
data=${ADAPTONE_DATA:-$root/../shared/data}
tree=$data/Tree.exr
if [ ! -f "$tree" ]; then
  tree=$root/tests/data/Tree_crop.exr
  echo "bench-e2e: no $data/Tree.exr; the clip is made from the 320×320 crop $tree (figures not comparable with PERFORMANCE.md)"
fi
cd "$work"
[ -f pq1080.mkv ] || "$root/target/release/examples/hdr10_clip" "$tree" pq1080.mkv 150 1920 1080
[ -f exr/timestamps.csv ] || "$A" sample tunnel --out exr --width 1920 --height 1080 --duration 5 -q

FF='ffmpeg -hide_banner -loglevel error -nostdin -y'
TM=zscale=t=linear:npl=100,format=gbrpf32le,zscale=p=bt709,tonemap=tonemap=hable:desat=0,zscale=t=bt709:m=bt709:r=tv,format=yuv420p
P=$root/pipelines
set -x
hyperfine --warmup 1 --runs ${RUNS:-3} --export-markdown video.md \
  -n "ffmpeg decode → x264 veryfast (codec floor)" "$FF -i pq1080.mkv -vf format=yuv420p -c:v libx264 -preset veryfast floor.mp4" \
  -n "adaptone → x264 veryfast" "$A run -q $P/hdr10-to-sdr.yaml --set input.path=pq1080.mkv --set output.path=$(pwd)/ours.mp4 --set output.preset=veryfast --set trace=null" \
  -n "ffmpeg zscale+tonemap=hable → x264 veryfast" "$FF -i pq1080.mkv -vf $TM -c:v libx264 -preset veryfast tm.mp4" \
  -n "adaptone → null" "$A run -q $P/hdr10-to-sdr.yaml --set input.path=pq1080.mkv --set 'output={kind: null}' --set trace=null" \
  -n "ffmpeg zscale+tonemap=hable → null" "$FF -i pq1080.mkv -vf $TM -f null -"
hyperfine --warmup 1 --runs ${RUNS:-3} --export-markdown exr.md \
  -n "pfstmo_pattanaik00 -t (EXR in, pfs out to /dev/null)" "sh -c 'pfsin --frames 0:149 exr/frame_%04d.exr | pfstmo_pattanaik00 -t --fps 30 > /dev/null'" \
  -n "adaptone (EXR in, null out)" "$A run -q $P/exr-sequence.yaml --set input.path=exr/frame_%04d.exr --set input.timestamps=exr/timestamps.csv --set 'output={kind: null}' --set trace=null"
set +x
# Peak memory as the pipeline reports it (getrusage), one more run:
"$A" run "$P/hdr10-to-sdr.yaml" --set input.path=pq1080.mkv --set output.path="$(pwd)/ours.mp4" --set output.preset=veryfast --set trace=null 2>&1 | grep "peak RSS" || true
echo "results: $work/video.md $work/exr.md (150 frames each)"
