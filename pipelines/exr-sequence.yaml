# An OpenEXR sequence (absolute or relative radiance) with per-frame
# timestamps, to a PNG sequence. Make a sequence to try it with:
#
#   adaptone sample tunnel --out out/tunnel-exr --width 640 --height 360 --duration 4
#   adaptone run pipelines/exr-sequence.yaml
input:
  kind: exr-sequence
  path: ../out/tunnel-exr/frame_%04d.exr
  timestamps: ../out/tunnel-exr/timestamps.csv   # or fps: 24000/1001
  # luminance_scale: 100      # cd/m² per unit, for relative data without whiteLuminance
model:
  init: steady
output:
  kind: png-sequence
  path: ../out/exr-sequence/frame_%04d.png
  bits: 8
trace: ../out/exr-sequence.trace.csv
