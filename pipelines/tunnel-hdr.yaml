# The tunnel walk of tunnel.yaml, shown on an HDR10 display (BT.2020, PQ,
# 1000 cd/m² peak, 0.005 cd/m² black): the exit's glare is real light up to
# the display's peak instead of SDR's clipped 100 cd/m² white. The output is
# HEVC Main 10 with BT.2020/PQ tags and HDR10 static metadata (the mastering
# display is this display; MaxCLL/MaxFALL are the peak, an upper bound, and
# the measured values are logged). Run with:
#
#   adaptone run pipelines/tunnel-hdr.yaml
#
# The HDR target is mapped by the simd kernel (the tables and the fused
# Y'CbCr pass decline PQ/HLG displays; docs/PERFORMANCE.md).
input:
  kind: synthetic
  scene: tunnel
  width: 1280
  height: 720
  fps: 30
  duration_s: 12
  tunnel:
    walking_speed_m_s: 1.5     # the exit (15 m away) is reached at t = 10 s
    exit_distance_m: 15
    tunnel_cd_m2: 15
    lamp_cd_m2: 2000
    road_cd_m2: 4000
    sky_cd_m2: 12000
model:
  init: steady                 # adapted to the first frame (inside the tunnel)
display:
  preset: hdr10-1000           # BT.2020, PQ, peak 1000, black 0.005, flare 0.001, adaptation 0.04
output:
  kind: video
  path: ../out/tunnel-hdr.mp4
  codec: libx265               # HEVC Main 10 (bits: 10 is the default for PQ)
  crf: 18
  preset: fast
trace: ../out/tunnel-hdr.trace.csv
plot: ../out/tunnel-hdr.png
