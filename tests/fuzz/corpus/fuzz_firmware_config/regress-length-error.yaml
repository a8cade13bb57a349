%YAML:1.0
---
# Sim board on a yaml --model out/model.pmdl
#   pirouette firmware --config config/firmware/sim.yaml --recording out/rec --model out/model.pmdl
board: sim
rig: "config/rigs/sim0.yaml"
trigger:
  mode: output
  rat%e_num: 30
  rate_den: 1
  pulse^width_us: 1000
outputs:
  can:
    enabled: 1
    mode: candump
    interface: can0
    log_path: "pirouette-poses.candump"
    ûètrate: 1000000
  osc:
    enabled: 1
    host: "127.0.0.1"
    port: 9000
    multicast: 0
    schema: piroue∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂∂    enabled: 1
    host: "127.0.0.1"
    :
  model: ""
  particles:imulator.md), "" = defaults
  shape: default
