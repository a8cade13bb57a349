# SPDX-License-Identifier: Apache-2.0
# Image evidence (paper §6, ref [4]): silhouettes, hierarchical voxels,
# Gaussian-blob appearance model and its EM fit. Runtime, box-side.
pirouette_component(NAME tracker_evidence
  SOURCES src/appearance.cpp src/silhouette.cpp src/voxels.cpp src/fit.cpp src/evidence.cpp
  PUBLIC_LIBS common Eigen3::Eigen)
