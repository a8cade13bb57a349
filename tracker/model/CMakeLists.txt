# SPDX-License-Identifier: Apache-2.0
# tracker_model: the schema of a Pirouette model image (what the sections
# mean). Box-side loader + host-side writer. Depends on image, and on
# tracker_body / tracker_evidence for the joint table and the blob record
# (both light: common + Eigen); never on tracker_learn.
pirouette_component(NAME tracker_model
  SOURCES src/load.cpp src/write.cpp src/example.cpp
  PUBLIC_LIBS image tracker_body tracker_evidence common Eigen3::Eigen
  PRIVATE_LIBS PkgConfig::SODIUM)
target_compile_definitions(tracker_model PRIVATE
  PIROUETTE_VERSION_NUMBER=${PROJECT_VERSION_MAJOR}*65536+${PROJECT_VERSION_MINOR}*256+${PROJECT_VERSION_PATCH})
if(PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(tracker_model PRIVATE -fsanitize=fuzzer-no-link)
endif()
