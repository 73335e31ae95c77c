# An HDR10 video (PQ, BT.2020) to SDR BT.709 H.264, with the eye adapting to
# the content over time (each frame's own timestamp; variable frame rate is
# kept as it is).
#
#   adaptone run pipelines/hdr10-to-sdr.yaml --set input.path=my-hdr10.mkv
input:
  kind: video
  path: hdr10.mkv              # replace, or --set input.path=… (relative to the current folder)
  # transfer: pq               # override a missing or wrong tag
  # hlg_peak: 1000             # for HLG input: nominal display peak, cd/m²
model:
  init: steady
display:
  peak: 100
output:
  kind: video
  path: ../out/hdr10-to-sdr.mp4
  codec: libx264
  crf: 18
  preset: medium
trace: ../out/hdr10-to-sdr.trace.csv
