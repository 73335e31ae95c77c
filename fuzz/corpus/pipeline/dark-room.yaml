# The paper's §6 experiment: a viewer comes out of a dark room into daylight
# at t = 0. The first frame (T = 0) is black — no light has been seen yet —,
# the frame at 300 ms is almost adapted, and the later frames show the fully
# adapted view. Frames at irregular times, so the output is a PNG sequence
# plus the trace (and its plot).
#
#   adaptone run pipelines/dark-room.yaml
input:
  kind: synthetic
  scene: dark-room
  width: 960
  height: 540
  dark_room:
    direction: dark-to-light
    daylight_cd_m2: 1000       # log-average of the scene outside
  timestamps_s: [0, 0.1, 0.3, 1, 3, 10, 30, 100, 300]
model:
  init: dark                   # dark-adapted: A = 1e-6 cd/m², pigments fully regenerated
display:
  peak: 100
output:
  kind: png-sequence
  path: ../out/dark-room/frame_%04d.png
trace: ../out/dark-room.trace.csv
plot: ../out/dark-room.png
