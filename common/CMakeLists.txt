# SPDX-License-Identifier: Apache-2.0
pirouette_component(NAME common
  SOURCES src/log.cpp src/rig.cpp src/rig_sanity.cpp
  PUBLIC_LIBS Eigen3::Eigen
  PRIVATE_LIBS OpenCV::runtime)
add_subdirectory(testing)
