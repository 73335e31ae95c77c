# An HDR10 video (PQ, BT.2020; say a 4000 cd/m² master) shown on a 1000 cd/m²
# HDR10 display, with the eye adapting to the content over time (each frame's
# own timestamp). The output is HEVC Main 10, BT.2020/PQ, with HDR10 static
# metadata for the target display: the mastering display colour volume is
# the target (BT.2020, 0.005–1000 cd/m²) and MaxCLL/MaxFALL are its peak, an
# upper bound written before the first frame; the run logs the measured
# values at the end. Highlights above what the target shows are compressed
# in order (monotone; tests/hdr_model.rs), never clipped into a flat patch
# while the eye is adapted to them. Every audio and subtitle stream, the
# chapters and metadata go through by stream copy (docs/PIPELINES.md).
#
#   adaptone run pipelines/hdr10-to-hdr10-1000.yaml --set input.path=master-4000.mkv
#
# The HDR target is mapped by the simd kernel; the fused Y'CbCr pass and the
# tables decline it (docs/PERFORMANCE.md).
input:
  kind: video
  path: hdr10.mkv              # replace, or --set input.path=… (relative to the current folder)
model:
  init: steady
  stat_stride: auto            # the statistic from one pixel per N×N cell, ≥ 500 000 a frame (1080p: 2×2, 2160p: 4×4; docs/MODEL.md); 1 = every pixel
display:
  preset: hdr10-1000           # BT.2020, PQ, peak 1000, black 0.005, flare 0.001, adaptation 0.04
  # peak: 600                  # a 600 cd/m² TV: keys beside the preset override it
output:
  kind: video
  path: ../out/hdr10-1000.mkv
  codec: libx265               # HEVC Main 10 (10 bits are the default for PQ)
  crf: 18
  preset: medium
trace: ../out/hdr10-1000.trace.csv
