%YAML:1.0
---
# The installed box configuration (/etc/pirouette/firmware.yaml, a conffile):
# V4L2 cameras by the rig's camera names, a GPIO trigger, SocketCAN + OSC
# outputs, the model from the A/B slots checked against the site's public key.
# Adapt devices, trigger line and output host to the installation
# (docs/deployment.md); `systemctl restart pirouette` applies changes.
board: linux
rig: "/etc/pirouette/rig.yaml"
trigger:
  mode: output
  rate_num: 30
  rate_den: 1
  pulse_width_us: 1000
  gpio_chip: gpiochip0
  gpio_line: 17
  active_high: 1
cameras:
  - { name: "office0", device: "/dev/video0", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
  - { name: "office1", device: "/dev/video2", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
  - { name: "office2", device: "/dev/video4", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
  - { name: "office3", device: "/dev/video6", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
outputs:
  can:
    enabled: 1
    mode: socketcan
    interface: can0
    bitrate: 500000    # the DBC's Baudrate; systemd-networkd brings can0 up at it (80-pirouette-can.network)
  osc:
    enabled: 1
    host: "127.0.0.1"
    port: 9000
    multicast: 0
    schema: pirouette
  mqtt:                # fleet status: retained JSON on pirouette/<box_id>/status, 1 Hz
    enabled: 0
    host: "127.0.0.1"
    port: 1883
    box_id: "kiosk-01"
    keepalive_s: 10
tracker:
  slot_a: "/var/lib/pirouette/slots/model.a"
  slot_b: "/var/lib/pirouette/slots/model.b"
  public_key: "/etc/pirouette/model.pub"
  particles: 500
  seed: 1
  deadline_ms: 33.3
  trial_frames: 300    # a newly installed slot is confirmed after this many good frame sets (10 s)
  relearn_empty_s: 120 # learn the background again after 2 min of empty scene (0 = only on command)
realtime:              # the frame loop's threads: SCHED_FIFO within the unit's LimitRTPRIO=90, memory locked
  enabled: 1
  lock_memory: 1
  prefault_stack_kib: 256
  trigger_priority: 80
  acquire_priority: 70
  process_priority: 60
  trigger_cpu: -1      # pin each thread to a core (e.g. 1, 2, 3 on a 4-core board); -1 = any
  acquire_cpu: -1
  process_cpu: -1
devices:               # a camera, CAN interface or GPIO chip missing or lost: reconnected with back-off
  retry_initial_ms: 500
  retry_max_ms: 8000
