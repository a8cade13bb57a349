%YAML:1.0
---
# The box: V4L2 cameras (one per rig camera, by the rig's camera name), a GPIO
# trigger driving the cameras' trigger inputs, SocketCAN + OSC outputs, the
# model from A/B slots checked against a public key. Names and numbers are
# an example rig (docs/hardware.md): adapt devices, line and controls.
#   pirouette firmware --config config/firmware/linux-example.yaml
board: linux
rig: "config/rigs/sim4.yaml"
trigger:
  mode: output
  rate_num: 30
  rate_den: 1
  pulse_width_us: 1000
  gpio_chip: gpiochip0
  gpio_line: 17
  active_high: 1
cameras:
  - { name: "office0", device: "/dev/v4l/by-path/platform-xhci-hcd.0-usb-0:1:1.0-video-index0", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
  - { name: "office1", device: "/dev/v4l/by-path/platform-xhci-hcd.0-usb-0:2:1.0-video-index0", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
  - { name: "office2", device: "/dev/v4l/by-path/platform-xhci-hcd.1-usb-0:1:1.0-video-index0", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
  - { name: "office3", device: "/dev/v4l/by-path/platform-xhci-hcd.1-usb-0:2:1.0-video-index0", trigger_control: "trigger_mode", trigger_on: 1, trigger_off: 0 }
outputs:
  can:
    enabled: 1
    mode: socketcan
    interface: can0
    bitrate: 1000000   # set with: ip link set can0 up type can bitrate 1000000
  osc:
    enabled: 1
    host: "192.168.1.50"
    port: 9000
    multicast: 0
    schema: pirouette
tracker:
  slot_a: "/var/lib/pirouette/model.a"
  slot_b: "/var/lib/pirouette/model.b"
  public_key: "/etc/pirouette/model.pub"
  particles: 500
  seed: 1
  deadline_ms: 33.3
