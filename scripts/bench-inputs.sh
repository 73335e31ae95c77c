#!/usr/bin/env bash
# The inputs of scripts/bench-e2e.sh and scripts/bench-curve.sh, made in
# WORKDIR if missing (never committed), and the tools they need:
#   pq1080.mkv / pq2160.mkv: 10-bit HEVC HDR10 clips from
#     ../shared/data/Tree.exr (or $ADAPTONE_DATA/Tree.exr, else the committed
#     crop); FRAMES (default 150) and FRAMES4K (default 60) frames; no 2160p
#     clip with SKIP_4K=1;
#   exr-zip/, exr-piz/, exr-dwaa/: the built-in tunnel at 1920×1080 as
#     OpenEXR half, absolute cd/m² (5 s, 150 frames), written by adaptone as
#     ZIP and recompressed by oiiotool.
# Installs hyperfine, openimageio-tools, python3-openimageio and numpy if
# missing, and builds adaptone and the clip maker (release).
#
#   scripts/bench-inputs.sh WORKDIR
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work=${1:?usage: scripts/bench-inputs.sh WORKDIR}
FRAMES=${FRAMES:-150}
FRAMES4K=${FRAMES4K:-60}
mkdir -p "$work"
scripts/setup.sh --cli
need=()
command -v hyperfine >/dev/null || need+=(hyperfine)
command -v oiiotool >/dev/null || need+=(openimageio-tools)
/usr/bin/python3 -c "import OpenImageIO, numpy" 2>/dev/null || need+=(python3-openimageio python3-numpy)
if [ ${#need[@]} -gt 0 ]; then
  echo "bench-inputs: installing ${need[*]}"
  SUDO=""; [ "$(id -u)" != 0 ] && SUDO=sudo
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
cargo build --release --locked --bin adaptone --example hdr10_clip
A=$root/target/release/adaptone
data=${ADAPTONE_DATA:-$root/../shared/data}
tree=$data/Tree.exr
if [ ! -f "$tree" ]; then
  tree=$root/tests/data/Tree_crop.exr
  echo "bench-inputs: no $data/Tree.exr; the clips are made from the 320×320 crop $tree (figures not comparable with PERFORMANCE.md)"
fi
cd "$work"
[ -f pq1080.mkv ] || "$root/target/release/examples/hdr10_clip" "$tree" pq1080.mkv "$FRAMES" 1920 1080
if [ "${SKIP_4K:-0}" != 1 ]; then
  [ -f pq2160.mkv ] || "$root/target/release/examples/hdr10_clip" "$tree" pq2160.mkv "$FRAMES4K" 3840 2160
fi
if [ ! -f exr-zip/timestamps.csv ]; then
  "$A" sample tunnel --out exr-zip --width 1920 --height 1080 --duration 5 -q
fi
for c in piz dwaa; do
  if [ ! -f exr-$c/timestamps.csv ]; then
    mkdir -p exr-$c
    for f in exr-zip/frame_*.exr; do oiiotool "$f" --compression $c -o exr-$c/"$(basename "$f")"; done
    cp exr-zip/timestamps.csv exr-$c/
  fi
done
