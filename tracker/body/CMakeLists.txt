# SPDX-License-Identifier: Apache-2.0
# The 19-DOF articulated body model of paper §3: joint table, forward
# kinematics (double + float), rotations/exp-map, features. Runtime, box-side.
pirouette_component(NAME tracker_body
  SOURCES src/body_model.cpp src/features.cpp src/calibration.cpp
  PUBLIC_LIBS common Eigen3::Eigen)
