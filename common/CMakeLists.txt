# SPDX-License-Identifier: Apache-2.0
pirouette_component(NAME common
  SOURCES src/config_reader.cpp src/log.cpp src/rig.cpp src/rig_sanity.cpp
  PUBLIC_LIBS Eigen3::Eigen OpenCV::runtime)  # config_reader.h hands out cv::FileNode
add_subdirectory(testing)
