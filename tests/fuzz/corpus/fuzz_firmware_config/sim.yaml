%YAML:1.0
---
# Sim board on a virtual clock. Live: the simulated rig renders sim.clip on
# the fly (no files in between); or a recording from `pirouette sim render`
# replayed at its recorded timing (--recording). Poses go to a candump log and
# OSC on loopback. Paths are relative to the working directory (the repo root).
#   pirouette firmware --config config/firmware/sim.yaml --model out/model.pmdl
#   pirouette firmware --config config/firmware/sim.yaml --recording out/rec --model out/model.pmdl
board: sim
rig: "config/rigs/sim4.yaml"
trigger:
  mode: output
  rate_num: 30
  rate_den: 1
  pulse_width_us: 1000
outputs:
  can:
    enabled: 1
    mode: candump
    interface: can0
    log_path: "pirouette-poses.candump"
    bitrate: 1000000
  osc:
    enabled: 1
    host: "127.0.0.1"
    port: 9000
    multicast: 0
    schema: pirouette
tracker:
  model: ""
  particles: 0
  seed: 1
  deadline_ms: 33.3
sim:
  clip: "tests/data/mocap/16_15_mb_120.bvh"   # or an .asf with amc:, or synthetic
  amc: ""
  frames: 0              # motion frames, 0 = the whole clip
  background_frames: 30  # empty-scene frames first: the evidence stage learns its background
  faults: ""             # sim config (noise, drift, faults: docs/simulator.md), "" = defaults
  shape: default
