#!/usr/bin/env bash
# Runs pipelines/hdr10-to-sdr.yaml on every real-shaped file of
# scripts/real-shapes.sh and prints one table row per shape: exit status,
# video frames in/out, other streams in/out, the audio − video start offset
# in/out, chapters in/out, and whether the input is unchanged.
#
#   scripts/real-shapes-report.sh [WORKDIR]     # default: a temporary folder
#
# Uses target/release/adaptone (built if missing), ffprobe and sha256sum.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
mkdir -p "$work/in" "$work/out"
bin=$root/target/release/adaptone
[ -x "$bin" ] || (cd "$root" && cargo build --release --locked -q)
[ -n "$(ls -A "$work/in")" ] || "$root/scripts/real-shapes.sh" "$work/in"

frames() { ffprobe -v error -select_streams v:0 -count_frames -show_entries stream=nb_read_frames -of csv=p=0 "$1" | grep -m1 . | cut -d, -f1; }
others() { ffprobe -v error -show_entries stream=codec_type,codec_name:stream_tags=language -of csv=p=0 "$1" \
  | awk -F, '$2!="video"{printf "%s%s:%s", (n++?" ":""), $1, ($3==""?"und":$3)}'; }
start() { ffprobe -v error -select_streams "$2" -show_entries stream=start_time -of csv=p=0 "$1" | head -1; }
offset() { local a v; a=$(start "$1" a:0); v=$(start "$1" v:0)
  if [ -n "$a" ] && [ "$a" != N/A ]; then awk -v a="$a" -v v="$v" 'BEGIN{printf "%+.3f", a-v}'; else echo "-"; fi; }
chapters() { ffprobe -v error -show_chapters -of csv=p=0 "$1" | wc -l; }

printf '| shape | exit | frames in/out | other streams in → out | A−V start in/out (s) | chapters | input unchanged |\n|---|---|---|---|---|---|---|\n'
for f in "$work"/in/*; do
  n=$(basename "$f"); stem=${n%.*}; ext=${n##*.}
  case $ext in mp4|mov|mkv) oe=$ext ;; *) oe=mkv ;; esac
  o=$work/out/$stem.$oe
  before=$(sha256sum "$f" | cut -d' ' -f1)
  set +e
  "$bin" run -q "$root/pipelines/hdr10-to-sdr.yaml" --set input.path="$f" --set output.path="$o" \
    --set output.preset=ultrafast --set trace="$work/out/$stem.trace.csv" 2>"$work/out/$stem.log"
  code=$?
  set -e
  after=$(sha256sum "$f" | cut -d' ' -f1)
  same=$([ "$before" = "$after" ] && echo yes || echo NO)
  if [ "$code" = 0 ]; then
    printf '| %s | %s | %s/%s | %s → %s | %s/%s | %s/%s | %s |\n' "$n" "$code" "$(frames "$f")" "$(frames "$o")" \
      "$(others "$f")" "$(others "$o")" "$(offset "$f")" "$(offset "$o")" "$(chapters "$f")" "$(chapters "$o")" "$same"
  else
    printf '| %s | %s | %s | %s | | | %s |\n' "$n" "$code" "$(frames "$f")/-" "$(head -c 160 "$work/out/$stem.log" | tr '\n|' '  ')" "$same"
  fi
done
