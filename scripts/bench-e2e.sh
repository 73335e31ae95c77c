#!/usr/bin/env bash
# End-to-end figures of issue 13, measured side by side in one run on the
# same inputs, with every ratio printed at the end:
#   - HDR10 → x264 veryfast against the codec floor (ffmpeg decode → x264);
#   - HDR10 → null against ffmpeg's zscale,tonemap=hable,zscale chain to null;
#   - EXR sequences (PIZ, ZIP, DWAA half) → null against OpenImageIO reading
#     the same files, and adaptone's reading alone (`adaptone bench read`);
#   - peak RSS to null, adaptone and ffmpeg's chain;
#   at 1080p and (unless SKIP_4K=1) at 2160p.
#
#   scripts/bench-e2e.sh [WORKDIR]        (default: target/bench-e2e)
#   RUNS=N (default 3)  FRAMES=N (1080p, default 150)  FRAMES4K=N (default 60)
#
# Needs (installed here if missing): ffmpeg, hyperfine, oiiotool and
# python3-openimageio (+ numpy). Inputs are generated in WORKDIR (never
# committed): pq1080.mkv / pq2160.mkv (10-bit HEVC HDR10 from
# ../shared/data/Tree.exr, or $ADAPTONE_DATA/Tree.exr, else the committed
# crop), and exr-{piz,zip,dwaa}/ (the built-in tunnel at 1920×1080, OpenEXR
# half, absolute cd/m², written by adaptone as ZIP and recompressed by
# oiiotool).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
work=${1:-target/bench-e2e}
RUNS=${RUNS:-3}
FRAMES=${FRAMES:-150}
FRAMES4K=${FRAMES4K:-60}
FRAMES=$FRAMES FRAMES4K=$FRAMES4K scripts/bench-inputs.sh "$work"
A=$root/target/release/adaptone
work=$(cd "$work" && pwd)
cd "$work"

FF='ffmpeg -hide_banner -loglevel error -nostdin -y'
TM=zscale=t=linear:npl=100,format=gbrpf32le,zscale=p=bt709,tonemap=tonemap=hable:desat=0,zscale=t=bt709:m=bt709:r=tv,format=yuv420p
P=$root/pipelines
ours="$A run -q $P/hdr10-to-sdr.yaml --set trace=null --set plot=null"
exr="$A run -q $P/exr-sequence.yaml --set trace=null --set plot=null --set 'output={kind: null}'"
oiio="/usr/bin/python3 $root/scripts/oiio-read.py"
# The floor also runs with transparent huge pages off, as adaptone runs
# when it encodes (src/cli/run.rs): libx264 asks for huge pages, and the
# kernel zeroing them cost the floor 0.4-2 CPU-s a 1080p run here, varying
# with the machine's state (docs/PERFORMANCE.md). That row is like for like.
nothp="$root/scripts/no-thp"
# The codec floor encodes with the settings our run encodes with: the
# pipeline's crf (hdr10-to-sdr.yaml: 18) and preset (veryfast, set below).
# ffmpeg's default crf is 23, which cost the floor 12 % less CPU (issue 13,
# fourth session).
crf=$(sed -n 's/^ *crf: *\([0-9.]*\).*/\1/p' "$root/pipelines/hdr10-to-sdr.yaml" | head -1)
X264="-c:v libx264 -preset veryfast -crf ${crf:-18}"

bench() { # name of the JSON, then hyperfine -n/command pairs
  local out=$1; shift
  hyperfine -N --warmup 1 --runs "$RUNS" --export-json "$out.json" --export-markdown "$out.md" "$@" >/dev/null
}
set -x
bench video1080 \
  -n floor "$FF -i pq1080.mkv -vf format=yuv420p $X264 floor.mp4" \
  -n floor-no-thp "$nothp $FF -i pq1080.mkv -vf format=yuv420p $X264 floor.mp4" \
  -n ours-x264 "$ours --set input.path=pq1080.mkv --set output.path=$(pwd)/ours.mp4 --set output.preset=veryfast" \
  -n chain-null "$FF -i pq1080.mkv -vf $TM -f null -" \
  -n ours-null "$ours --set input.path=pq1080.mkv --set 'output={kind: null}'"
for c in piz zip dwaa; do
  bench exr-$c \
    -n oiio-read "$oiio exr-$c" \
    -n ours-read "$A bench read --input exr-$c/frame_%04d.exr" \
    -n ours-null "$exr --set input.path=exr-$c/frame_%04d.exr --set input.timestamps=exr-$c/timestamps.csv"
done
if [ "${SKIP_4K:-0}" != 1 ]; then
  bench video2160 \
    -n floor "$FF -i pq2160.mkv -vf format=yuv420p $X264 floor4k.mp4" \
    -n floor-no-thp "$nothp $FF -i pq2160.mkv -vf format=yuv420p $X264 floor4k.mp4" \
    -n ours-x264 "$ours --set input.path=pq2160.mkv --set output.path=$(pwd)/ours4k.mp4 --set output.preset=veryfast" \
    -n chain-null "$FF -i pq2160.mkv -vf $TM -f null -" \
    -n ours-null "$ours --set input.path=pq2160.mkv --set 'output={kind: null}'"
fi
# Peak RSS (GNU time's maximum resident set size), one run each.
rss() { /usr/bin/time -f %M "$@" 2>&1 >/dev/null | tail -1; }
{
  echo "ours-null-1080 $(rss $ours --set input.path=pq1080.mkv --set 'output={kind: null}')"
  echo "chain-null-1080 $(rss $FF -i pq1080.mkv -vf $TM -f null -)"
  if [ "${SKIP_4K:-0}" != 1 ]; then
    echo "ours-null-2160 $(rss $ours --set input.path=pq2160.mkv --set 'output={kind: null}')"
    echo "chain-null-2160 $(rss $FF -i pq2160.mkv -vf $TM -f null -)"
  fi
} > rss.txt
set +x
FRAMES=$FRAMES FRAMES4K=$FRAMES4K /usr/bin/python3 - <<'EOF'
import json, os
def load(name):
    if not os.path.exists(name + ".json"):
        return None
    return {r["command"]: r for r in json.load(open(name + ".json"))["results"]}
def med(r): return r["median"]
def cpu(r): return r["user"] + r["system"]
print("\n## bench-e2e: medians of %s runs (hyperfine), one run of every command" % os.environ.get("RUNS", "3"))
print("\n| what | adaptone | peer | ratio (peer time / adaptone time) | goal |")
print("|---|---|---|---|---|")
for tag, n in (("1080", int(os.environ["FRAMES"])), ("2160", int(os.environ["FRAMES4K"]))):
    v = load("video" + tag)
    if not v:
        continue
    f = lambda k: "%.2f s (%.1f fps, %.0f CPU-ms/frame)" % (med(v[k]), n / med(v[k]), 1000 * cpu(v[k]) / n)
    print("| %sp HDR10 → x264 veryfast vs ffmpeg decode → x264 (codec floor) | %s | %s | **%.2f ×** | ≥ 0.8 |" % (
        tag, f("ours-x264"), f("floor"), med(v["floor"]) / med(v["ours-x264"])))
    if "floor-no-thp" in v:
        print("| %sp HDR10 → x264 veryfast vs the codec floor with huge pages off (like for like) | %s | %s | **%.2f ×** | ≥ 0.8 |" % (
            tag, f("ours-x264"), f("floor-no-thp"), med(v["floor-no-thp"]) / med(v["ours-x264"])))
    print("| %sp HDR10 → null vs ffmpeg zscale,tonemap=hable,zscale → null | %s | %s | **%.2f ×** | ≥ 1.5 |" % (
        tag, f("ours-null"), f("chain-null"), med(v["chain-null"]) / med(v["ours-null"])))
for c in ("piz", "zip", "dwaa"):
    e = load("exr-" + c)
    if not e:
        continue
    n = len([f for f in os.listdir("exr-" + c) if f.endswith(".exr")])
    f = lambda k: "%.2f s (%.1f fps, %.0f CPU-ms/frame)" % (med(e[k]), n / med(e[k]), 1000 * cpu(e[k]) / n)
    print("| EXR %s 1080p → null vs OpenImageIO reading the frames | %s | %s | **%.2f ×** | ≥ 0.8 |" % (
        c.upper(), f("ours-null"), f("oiio-read"), med(e["oiio-read"]) / med(e["ours-null"])))
    print("| EXR %s 1080p, reading alone (`adaptone bench read`) vs OpenImageIO | %s | %s | **%.2f ×** | ≥ 1 |" % (
        c.upper(), f("ours-read"), f("oiio-read"), med(e["oiio-read"]) / med(e["ours-read"])))
rss = dict(l.split() for l in open("rss.txt") if len(l.split()) == 2)
for tag, goal in (("1080", 250), ("2160", 500)):
    if "ours-null-" + tag in rss:
        print("| %sp peak RSS to null | %d MiB | %d MiB (ffmpeg chain) | | ≤ %d MiB |" % (
            tag, int(rss["ours-null-" + tag]) // 1024, int(rss["chain-null-" + tag]) // 1024, goal))
EOF
echo "hyperfine tables: $work/*.md; commands: above (set -x)"
