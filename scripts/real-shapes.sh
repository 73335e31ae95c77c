#!/usr/bin/env bash
# Makes small video files shaped like the ones people actually have, with
# tools other than adaptone (the ffmpeg CLI, x265's own CLI, mkvmerge from
# mkvtoolnix), for the real-files tests (tests/real_files.rs) and by hand:
#
#   scripts/real-shapes.sh DIR            # every shape into DIR (320×180, 1–3 s each)
#   scripts/real-shapes.sh DIR NAME...    # only these shapes
#   scripts/real-shapes.sh --list         # the shape names, one per line
#
# Each shape is DIR/NAME.EXT; nothing is committed. Needs ffmpeg, x265 and
# mkvmerge on PATH (scripts/setup.sh --cli installs them).
set -euo pipefail

SHAPES=(
  movie-hdr10-mkvmerge   # HEVC PQ + mastering SEI (x265 CLI), 24000/1001, AC-3 5.1 + AAC stereo, SRT, chapters, a font (mkvmerge)
  hdr10-aac-ffmpeg-mkv   # HEVC PQ MKV + AAC, remuxed by ffmpeg (the false "truncated" of issue 14)
  mp4-aac                # HEVC PQ MP4 + AAC written by ffmpeg (edit list, AAC priming)
  mp4-aac-faststart      # the same with +faststart
  mp4-cut                # the MP4 cut with -ss 1 -c copy (non-zero start, edit list)
  mov-timecode-pcm       # ProRes 422 HQ 10-bit MOV (SDR: FFmpeg 5.1's prores_ks writes no colour tags), timecode track, PCM audio
  ts-far-start           # MPEG-TS (HEVC PQ + AAC) starting 2 s before the 2^33 wrap of the 90 kHz clock
  hevc-open-gop          # x265 CLI defaults (open GOP, B-pyramid) in MP4, short keyint
  vfr-audio              # variable frame rate H.264 + AAC in MKV
  hlg                    # HEVC HLG (arib-std-b67) MP4 + AAC
  vp9-pq-webm            # VP9 profile 2 (10-bit PQ) + Opus in WebM
  av1-10bit              # AV1 10-bit PQ (SVT-AV1) + Opus in MKV
  dnxhr-hqx              # DNxHR HQX 10-bit 4:2:2 MOV + PCM
  sdr-h264               # plain 8-bit SDR BT.709 H.264 MP4 + AAC
  rotated                # SDR H.264 MP4 shot in portrait: a 90° display matrix
  multi-audio            # HEVC PQ MKV with three AAC tracks (eng, fre, ger) by ffmpeg
)

if [ "${1:-}" = "--list" ]; then printf '%s\n' "${SHAPES[@]}"; exit 0; fi
[ $# -ge 1 ] || { sed -n '2,12p' "$0"; exit 2; }
out=$1; shift
want=("$@"); [ ${#want[@]} -gt 0 ] || want=("${SHAPES[@]}")
for t in ffmpeg x265 mkvmerge; do
  command -v "$t" >/dev/null || { echo "real-shapes: '$t' not found: run scripts/setup.sh --cli" >&2; exit 1; }
done
mkdir -p "$out"
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT

ff() { ffmpeg -hide_banner -nostdin -loglevel error -y "$@"; }
W=320; H=180
PQ=(-color_primaries bt2020 -color_trc smpte2084 -colorspace bt2020nc)
HLG=(-color_primaries bt2020 -color_trc arib-std-b67 -colorspace bt2020nc)
MD='G(13250,34500)B(7500,3000)R(34000,16000)WP(15635,16450)L(10000000,50)'
# A moving test pattern as 10-bit Y'CbCr (its codes stand for PQ here).
src10() { # $1 = rate, $2 = seconds
  echo -f lavfi -i "testsrc2=size=${W}x${H}:rate=$1:duration=$2,format=yuv420p10le"
}
sine() { # $1 = seconds, $2 = frequency
  echo -f lavfi -i "sine=frequency=${2:-440}:sample_rate=48000:duration=$1"
}

make_one() {
  local name=$1
  case "$name" in
  movie-hdr10-mkvmerge)
    # The video by x265's own CLI from raw 10-bit frames.
    ff $(src10 24000/1001 3) -f yuv4mpegpipe -strict -1 "$work/v.y4m"
    x265 --input "$work/v.y4m" --output-depth 10 --profile main10 --preset ultrafast \
      --keyint 24 --colorprim bt2020 --transfer smpte2084 --colormatrix bt2020nc \
      --master-display "$MD" --max-cll 1000,400 --hdr10 --log-level error -o "$work/v.hevc"
    ff -f lavfi -i "sine=frequency=300:sample_rate=48000:duration=3" -filter_complex \
      "[0]pan=5.1|c0=c0|c1=c0|c2=c0|c3=c0|c4=c0|c5=c0" -c:a ac3 -b:a 192k "$work/a51.ac3"
    ff $(sine 3 600) -ac 2 -c:a aac "$work/st.m4a"
    printf '1\n00:00:00,500 --> 00:00:01,500\nHello\n\n2\n00:00:02,000 --> 00:00:02,800\nWorld\n' >"$work/s.srt"
    printf 'CHAPTER01=00:00:00.000\nCHAPTER01NAME=Start\nCHAPTER02=00:00:01.500\nCHAPTER02NAME=Middle\n' >"$work/ch.txt"
    # A font attachment, as fansub and Blu-ray remuxes carry (content is not parsed).
    printf 'OTTO-not-a-real-font' >"$work/Subs Font.ttf"
    mkvmerge -q -o "$out/$name.mkv" --title "Test movie" --chapters "$work/ch.txt" \
      --attachment-mime-type font/ttf --attach-file "$work/Subs Font.ttf" \
      --default-duration 0:24000/1001p --language 0:und "$work/v.hevc" \
      --language 0:eng --track-name 0:"Surround 5.1" "$work/a51.ac3" \
      --language 0:fre --default-track-flag 0:0 "$work/st.m4a" \
      --language 0:eng --forced-display-flag 0:1 "$work/s.srt"
    ;;
  hdr10-aac-ffmpeg-mkv)
    ff $(src10 30 2) -c:v libx265 -preset ultrafast \
      -x265-params "log-level=error:hdr10=1:master-display=$MD:max-cll=1000,400" "${PQ[@]}" "$work/clip.mkv"
    ff -i "$work/clip.mkv" $(sine 1.5) -map 0:v -map 1:a -c:v copy -c:a aac "$out/$name.mkv"
    ;;
  mp4-aac)
    ff $(src10 25 2) $(sine 2) -c:v libx265 -preset ultrafast -x265-params log-level=error \
      "${PQ[@]}" -tag:v hvc1 -c:a aac -metadata:s:a:0 language=eng "$out/$name.mp4"
    ;;
  mp4-aac-faststart)
    ff $(src10 25 2) $(sine 2) -c:v libx265 -preset ultrafast -x265-params log-level=error \
      "${PQ[@]}" -tag:v hvc1 -c:a aac -metadata:s:a:0 language=eng -movflags +faststart "$out/$name.mp4"
    ;;
  mp4-cut)
    ff $(src10 25 3) $(sine 3) -c:v libx265 -preset ultrafast -x265-params log-level=error:keyint=10 \
      "${PQ[@]}" -tag:v hvc1 -c:a aac "$work/long.mp4"
    ff -ss 1.1 -i "$work/long.mp4" -c copy "$out/$name.mp4"
    ;;
  mov-timecode-pcm)
    ff -f lavfi -i "testsrc2=size=${W}x${H}:rate=24:duration=2,format=yuv422p10le" $(sine 2) \
      -c:v prores_ks -profile:v 3 -color_primaries bt709 -color_trc bt709 -colorspace bt709 -timecode 01:00:00:00 -c:a pcm_s16le \
      -metadata title="ProRes master" "$out/$name.mov"
    ;;
  ts-far-start)
    # 95442 s: the 33-bit 90 kHz clock wraps at 95443.7 s, 1.7 s in.
    ff $(src10 25 3) $(sine 3) -c:v libx265 -preset ultrafast -x265-params log-level=error \
      "${PQ[@]}" -c:a aac -output_ts_offset 95442 -f mpegts "$out/$name.ts"
    ;;
  hevc-open-gop)
    ff $(src10 24 3) -f yuv4mpegpipe -strict -1 "$work/v.y4m"
    x265 --input "$work/v.y4m" --output-depth 10 --profile main10 --keyint 20 --min-keyint 20 \
      --colorprim bt2020 --transfer smpte2084 --colormatrix bt2020nc --log-level error -o "$work/v.hevc"
    ff $(sine 3) -c:a aac "$work/a.m4a"
    mkvmerge -q -o "$work/v.mkv" --default-duration 0:24p "$work/v.hevc" "$work/a.m4a"
    ff -i "$work/v.mkv" -c copy -tag:v hvc1 "$out/$name.mp4"
    ;;
  vfr-audio)
    ff -f lavfi -i "testsrc2=size=${W}x${H}:rate=30:duration=3" $(sine 3) \
      -vf "setpts='if(lt(N,30),N/(30*TB),(30+(N-30)*2)/(30*TB))'" -fps_mode vfr \
      -c:v libx264 -preset ultrafast -c:a aac "$out/$name.mkv"
    ;;
  hlg)
    ff $(src10 25 2) $(sine 2) -c:v libx265 -preset ultrafast -x265-params log-level=error \
      "${HLG[@]}" -tag:v hvc1 -c:a aac "$out/$name.mp4"
    ;;
  vp9-pq-webm)
    ff $(src10 25 1) $(sine 1) -c:v libvpx-vp9 -profile:v 2 -deadline realtime -cpu-used 8 -b:v 300k \
      "${PQ[@]}" -c:a libopus "$out/$name.webm"
    ;;
  av1-10bit)
    ff $(src10 25 1) $(sine 1) -c:v libsvtav1 -preset 12 "${PQ[@]}" -c:a libopus "$out/$name.mkv" 2>/dev/null
    ;;
  dnxhr-hqx)
    ff -f lavfi -i "testsrc2=size=${W}x${H}:rate=25:duration=1,format=yuv422p10le" $(sine 1) \
      -c:v dnxhd -profile:v dnxhr_hqx "${PQ[@]}" -c:a pcm_s16le "$out/$name.mov"
    ;;
  sdr-h264)
    ff -f lavfi -i "testsrc2=size=${W}x${H}:rate=25:duration=2" $(sine 2) -c:v libx264 -preset ultrafast \
      -pix_fmt yuv420p -color_primaries bt709 -color_trc bt709 -colorspace bt709 -c:a aac "$out/$name.mp4"
    ;;
  rotated)
    ff -f lavfi -i "testsrc2=size=${W}x${H}:rate=25:duration=1" $(sine 1) -c:v libx264 -preset ultrafast \
      -pix_fmt yuv420p -color_primaries bt709 -color_trc bt709 -colorspace bt709 -c:a aac "$work/r.mp4"
    # FFmpeg 5.1 writes the display matrix of a "rotate" tag on stream copy only.
    ff -i "$work/r.mp4" -c copy -metadata:s:v:0 rotate=90 -metadata:s:v:0 language=eng "$out/$name.mp4"
    ;;
  multi-audio)
    ff $(src10 25 2) $(sine 2 300) $(sine 2 500) $(sine 2 700) -map 0 -map 1 -map 2 -map 3 \
      -c:v libx265 -preset ultrafast -x265-params log-level=error "${PQ[@]}" -c:a aac \
      -metadata:s:a:0 language=eng -metadata:s:a:1 language=fre -metadata:s:a:2 language=ger \
      -disposition:a:1 0 "$out/$name.mkv"
    ;;
  *) echo "real-shapes: unknown shape '$name' (see --list)" >&2; return 2 ;;
  esac
}

for n in "${want[@]}"; do make_one "$n"; done
