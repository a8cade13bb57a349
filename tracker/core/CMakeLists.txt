# SPDX-License-Identifier: Apache-2.0
# tracker_core: the runtime particle filter (latent space + VLMM), its
# likelihoods (blob KL, 2-D keypoints), the §7 baselines. Box-side: links
# only common and Eigen (and, when they exist, the body model, model image
# and appearance model targets through the adapters below).
pirouette_component(NAME tracker_core
  SOURCES
    src/latent_model.cpp
    src/gp_mean.cpp
    src/dynamics.cpp
    src/particle_filter.cpp
  PUBLIC_LIBS common Eigen3::Eigen)

# Test-only: the allocation tripwire (replaces global operator new / malloc).
# Never link it into the firmware.
pirouette_component(NAME tracker_core_tripwire
  SOURCES src/testing/alloc_tripwire.cpp
  PUBLIC_LIBS Eigen3::Eigen)
target_compile_definitions(tracker_core_tripwire PUBLIC EIGEN_RUNTIME_NO_MALLOC)
