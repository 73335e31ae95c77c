# Driving out of the tunnel (12 m/s, 43 km/h): the view changes from tunnel
# to daylight in about half a second, faster than the eye's neural filters
# (80 ms cones, 150 ms rods), so the first frames outside are overexposed
# and the view settles over the next ≈ 0.3 s. Compare with tunnel.yaml
# (walking), where the eye keeps up with the growing exit.
#
#   adaptone run pipelines/tunnel-drive.yaml
#
# Every key is documented in docs/PIPELINES.md. Relative paths are relative
# to this file's folder.
input:
  kind: synthetic
  scene: tunnel
  width: 1280
  height: 720
  fps: 30
  duration_s: 4
  tunnel:
    walking_speed_m_s: 12      # the exit (36 m away) is reached at t = 3 s
    exit_distance_m: 36
    tunnel_cd_m2: 15
    lamp_cd_m2: 2000
    road_cd_m2: 4000
    sky_cd_m2: 12000
model:
  init: steady                 # adapted to the first frame (inside the tunnel)
display:
  peak: 100                    # cd/m²
  flare: 0.01
  adaptation: 0.2
output:
  kind: video
  path: ../out/tunnel-drive.mp4
  codec: libx264
  crf: 18
  preset: fast
trace: ../out/tunnel-drive.trace.csv
plot: ../out/tunnel-drive.png
