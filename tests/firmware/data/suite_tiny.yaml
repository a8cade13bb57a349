%YAML:1.0
---
# A deliberately small training config for the `pirouette bench suite` smoke
# test (tests/firmware/cli_suite_test.sh): two jumping-jack takes, few GPLVM
# iterations and components, so leave-one-take-out trains in seconds. Not
# for accuracy numbers (config/train/jumping-jacks.yaml is).
name: suite-tiny
clips:
  - motion: ../../data/learn/clips/13_30_jj.amc
    skeleton: ../../data/learn/clips/13.asf
  - motion: ../../data/learn/clips/14_14_jj.amc
    skeleton: ../../data/learn/clips/14.asf
fps: 30
super_fps: 120
heldout_every: 10
gplvm:
  latent_dim: 3
  pseudo_inputs: 20
  iterations: 40
  scaling: per_dim
  bc_gamma_scale: 2.0
  threads: 1
uncertainty:
  samples: 10
  threads: 1
cluster:
  max_components: 6
  min_components: 3
  max_points: 300
  iterations: 30
  cov_iterations: 1
  threads: 1
vlmm:
  max_memory: 3
  min_context_prob: 0.001
  min_gain: [0.001]
  smoothing: [0.1]
  phase_offsets: 2
  folds: 2
