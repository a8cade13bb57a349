# SPDX-License-Identifier: Apache-2.0
# Host-only motion capture: BVH and ASF/AMC readers, retargeting onto the
# 19-DOF body model, resampling, BVH writer (paper §3).
pirouette_component(NAME tracker_mocap
  SOURCES src/text.cpp src/bvh_reader.cpp src/asf_amc_reader.cpp src/clip.cpp
          src/retarget.cpp src/resample.cpp src/bvh_writer.cpp
  PUBLIC_LIBS tracker_body Eigen3::Eigen)
