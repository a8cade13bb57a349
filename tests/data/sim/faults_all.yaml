%YAML:1.0
---
# Every fault the simulator knows, for docs/simulator.md and the config test.
# Frame numbers are trigger slots (= trigger_seq in frames.csv).
seed: 7
noise_sigma: 2.5
illumination_drift: 0.05
drift_period_s: 20.
shadows: 1
shadow_strength: 0.45
background_frames: 30
trigger:
   missed_pulses: [ 45, 46 ]
   miss_probability: 0.
camera_defaults:
   exposure_ms: 8.
   readout_ms: 6.
   jitter_us: 50.
cameras:
   - { index: 0, offset_us: 120., exposure_jumps: [ 60, 1.5, 75, 1.0 ] }
   - { index: 1, drop_frames: [ 35, 36, 37 ], drop_probability: 0.02 }
   - { index: 2, late_frames: [ 40, 50 ], late_ms: 45. }
   - { index: 3, die_at: 52, revive_at: 64 }
   - { index: 4, noise_sigma: 4., noise_burst: [ 70, 80 ], noise_burst_factor: 3. }
occluder:
   from: 55
   to: 85
   a: [ -1200., 0., 900. ]
   b: [ -1200., 1900., 900. ]
   radius: 170.
   velocity: [ 400., 0., 0. ]
   colour: [ 120, 80, 50 ]
