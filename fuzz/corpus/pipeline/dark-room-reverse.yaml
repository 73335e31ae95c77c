# The reverse of the paper's §6 experiment: from daylight (1000 cd/m²) into a
# dim room (0.1 cd/m²) at t = 0. The room is black at first, and takes
# minutes to come back because the pigments regenerate slowly (τ = 110 s for
# cones, 400 s for rods).
#
#   adaptone run pipelines/dark-room-reverse.yaml
input:
  kind: synthetic
  scene: dark-room
  width: 960
  height: 540
  dark_room:
    direction: light-to-dark
    daylight_cd_m2: 1000
    room_cd_m2: 0.1
  timestamps_s: [0, 0.1, 1, 10, 30, 60, 120, 300, 600, 1200, 1800]
model:
  init: steady                 # adapted to the daylight frame at t = 0
output:
  kind: png-sequence
  path: ../out/dark-room-reverse/frame_%04d.png
trace: ../out/dark-room-reverse.trace.csv
plot: ../out/dark-room-reverse.png
