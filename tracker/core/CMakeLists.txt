# SPDX-License-Identifier: Apache-2.0
# tracker_core: the runtime particle filter (latent space + VLMM), its
# likelihoods (blob KL, 2-D keypoints), the §7 baselines. Box-side: links
# common, Eigen, the body model (FK), the appearance model (blobs) and the
# model image schema (zero-copy views; model_adapter.cpp).
pirouette_component(NAME tracker_core
  SOURCES
    src/latent_model.cpp
    src/gp_mean.cpp
    src/dynamics.cpp
    src/particle_filter.cpp
    src/blob_scorer.cpp
    src/model_adapter.cpp
    src/baselines.cpp
    src/keypoint_scorer.cpp
    src/heading_monitor.cpp
    src/refine.cpp
    src/model_fit_monitor.cpp
  PUBLIC_LIBS common tracker_body tracker_evidence tracker_model Eigen3::Eigen)
