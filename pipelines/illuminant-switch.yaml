# The eye's white over time (issue 10): a grey-card room lit by D65 daylight;
# at 10 s a door closes and only tungsten (illuminant A) lights it, at the
# same luminance (50 cd/m²); at 190 s the door opens again. The scene states
# no white, so `scene_white: auto` estimates it from each frame. The grey
# card turns orange at the switch, then re-balances: half at once (the fast
# component), the rest with a half-life of 27.5 s, to the degree of
# adaptation CAT16 gives at 50 cd/m² (D ≈ 0.90). Back in daylight it looks
# blue for a while. The trace has the adapted white (white_x, white_y).
#
#   adaptone run pipelines/illuminant-switch.yaml
input:
  kind: synthetic
  scene: illuminant-switch
  width: 320
  height: 180
  fps: 5
  duration_s: 250
model:
  scene_white: auto
output:
  kind: png-sequence
  path: ../out/illuminant-switch/frame_%04d.png
trace: ../out/illuminant-switch.trace.csv
plot: ../out/illuminant-switch.png
