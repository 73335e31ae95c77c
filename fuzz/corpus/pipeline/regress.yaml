# Frame-timing regression runs: `adaptone regress pipelines/regress.yaml`.
# Each run is a shipped pipeline at a small size; its trace must match the
# golden trace in tests/golden/ (compared by presentation time). After a
# change whose effect on the trajectory is intended and checked, rewrite the
# goldens with `--bless` and commit them.
tolerances:
  "*": { abs: 1.0e-12, rel: 1.0e-9 }
runs:
  - name: tunnel
    pipeline: tunnel.yaml
    set: ["input.width=96", "input.height=54", "output={kind: null}"]
    golden: ../tests/golden/tunnel.trace.csv
  - name: tunnel-24fps
    pipeline: tunnel.yaml
    set: ["input.width=96", "input.height=54", "input.fps=24", "output={kind: null}"]
    golden: ../tests/golden/tunnel-24fps.trace.csv
  - name: dark-room
    pipeline: dark-room.yaml
    set: ["input.width=96", "input.height=54"]
    golden: ../tests/golden/dark-room.trace.csv
    frames: ../tests/golden/dark-room-frames   # and its output frames, by ΔE₀₀
  - name: dark-room-reverse
    pipeline: dark-room-reverse.yaml
    set: ["input.width=96", "input.height=54", "output={kind: null}"]
    golden: ../tests/golden/dark-room-reverse.trace.csv
  - name: tunnel-drive
    pipeline: tunnel-drive.yaml
    set: ["input.width=96", "input.height=54", "output={kind: null}"]
    golden: ../tests/golden/tunnel-drive.trace.csv
