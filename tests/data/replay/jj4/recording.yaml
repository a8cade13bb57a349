%YAML:1.0
---
format_version: 1
generator: "pirouette sim render 0.1.0"
seed: "3"
clip: "tests/data/learn/clips/14.asf tests/data/learn/clips/14_14_jj.amc"
frame_count: 40
background_frames: 22
camera_count: 4
