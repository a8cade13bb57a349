# SPDX-License-Identifier: Apache-2.0
# hal_sim: the simulated rig (virtual clock, trigger, cameras, renderer,
# faults). Knows nothing of tracking: the body arrives as primitives.
pirouette_component(NAME hal_sim
  SOURCES src/world.cpp src/renderer.cpp src/scene.cpp src/figure.cpp src/config.cpp
  PUBLIC_LIBS hal common
  PRIVATE_LIBS OpenCV::runtime)
