# The main job: walking out of a tunnel, as an adapting eye would see it.
#
# The viewer has been in the dim tunnel (≈15 cd/m²) long enough to adapt to
# it, and walks toward the sunlit exit (road 4000 cd/m², sky 12000 cd/m²).
# The exit glares white while the eye is adapted to the tunnel; once outside
# it settles within about a second. Run with:
#
#   adaptone run pipelines/tunnel.yaml          (or scripts/main.sh)
#
# Every key is documented in docs/PIPELINES.md. Relative paths are relative
# to this file's folder.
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
  peak: 100                    # cd/m²
  flare: 0.01
  adaptation: 0.2
output:
  kind: video
  path: ../out/tunnel.mp4
  codec: libx264
  crf: 18
  preset: fast
trace: ../out/tunnel.trace.csv
plot: ../out/tunnel.png
