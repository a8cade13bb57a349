%YAML:1.0
---
# Subject 05's dances (CMU 05_02 ... 05_20, ballet-like: arabesques,
# pirouettes, jetes), as the paper's ballet model (§7): q = 5, M = 200,
# VLMM memory L = 10. Copies in tests/data/learn/clips. Paths relative to this file.
name: dance
clips:
  - { motion: ../../tests/data/learn/clips/05_02.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_03.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_04.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_05.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_06.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_07.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_10.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_13.amc, skeleton: ../../tests/data/learn/clips/05.asf }
  - { motion: ../../tests/data/learn/clips/05_20.amc, skeleton: ../../tests/data/learn/clips/05.asf }
fps: 30
super_fps: 300
heldout_every: 10
gplvm:
  latent_dim: 5
  pseudo_inputs: 200
  iterations: 400
  scaling: per_dim
  bc_gamma_scale: 2.0
  threads: 1
uncertainty:
  samples: 50
  threads: 2
# Figueiredo-Jain from 100 components: with d = 10 a component needs
# N_par / 2 = 32.5 points of support, so the point cap bounds the count it can
# keep (docs/learning.md, "Clustering"). 6000 of the ~21900 super-sampled points,
# evenly spaced in time; E-step and M-step on both cores.
cluster:
  max_components: 100
  min_components: 35
  max_points: 6000
  iterations: 60
  descent_iterations: 8
  cov_iterations: 1
  threads: 2
# VLMM: min_gain and smoothing are chosen from these grids by k-fold over
# contiguous time blocks (docs/learning.md "VLMM -> PFSA"); the held-out
# log-loss in the report is the nested k-fold figure.
vlmm:
  max_memory: 10
  min_context_prob: 0.001
  min_gain: [0, 0.0001, 0.001, 0.01, 0.1]
  smoothing: [0.01, 0.03, 0.1, 0.3]
  phase_offsets: 10
  folds: 5
