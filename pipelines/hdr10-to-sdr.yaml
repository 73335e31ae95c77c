# An HDR10 video (PQ, BT.2020) to SDR BT.709 H.264, with the eye adapting to
# the content over time (each frame's own timestamp; variable frame rate is
# kept as it is). Every audio and subtitle stream, the attachments, chapters
# and metadata go through by stream copy (`streams:`, docs/PIPELINES.md);
# the output is Matroska so that any of them fits (MP4 cannot hold SRT or
# PGS subtitles or fonts: set output.path=….mp4 and streams.subtitles=none).
#
#   adaptone run pipelines/hdr10-to-sdr.yaml --set input.path=my-hdr10.mkv
input:
  kind: video
  path: hdr10.mkv              # replace, or --set input.path=… (relative to the current folder)
  # transfer: pq               # override a missing or wrong tag
  # hlg_peak: 1000             # for HLG input: nominal display peak, cd/m²
model:
  init: steady
  stat_stride: auto            # the statistic from one pixel per N×N cell, ≥ 500 000 a frame (1080p: 2×2, 2160p: 4×4; docs/MODEL.md); 1 = every pixel
display:
  peak: 100
output:
  kind: video
  path: ../out/hdr10-to-sdr.mkv
  codec: libx264
  crf: 18
  preset: medium
# streams:                    # default: everything goes through
#   audio: all                 # all | none | [1, eng]  (input stream index or language)
#   subtitles: all
#   attachments: all
#   chapters: true
#   metadata: true
trace: ../out/hdr10-to-sdr.trace.csv
