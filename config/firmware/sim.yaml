%YAML:1.0
---
# Sim board: a recording from `pirouette sim render` replayed at its recorded
# timing on a virtual clock. Poses go to a candump log and OSC on loopback.
#   pirouette firmware --config config/firmware/sim.yaml --rig config/rigs/sim4.yaml \
#     --recording out/rec --model out/model.pmdl
board: sim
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
