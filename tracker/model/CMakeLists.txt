# SPDX-License-Identifier: Apache-2.0
# tracker_model: the schema of a Pirouette model image (what the sections
# mean). Box-side loader + host-side writer; depends on image only.
pirouette_component(NAME tracker_model
  SOURCES src/load.cpp src/write.cpp
  PUBLIC_LIBS image common Eigen3::Eigen
  PRIVATE_LIBS PkgConfig::SODIUM)
target_compile_definitions(tracker_model PRIVATE
  PIROUETTE_VERSION_NUMBER=${PROJECT_VERSION_MAJOR}*65536+${PROJECT_VERSION_MINOR}*256+${PROJECT_VERSION_PATCH})
