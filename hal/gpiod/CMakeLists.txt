# SPDX-License-Identifier: Apache-2.0
# GPIO trigger: pulse train out and/or external sync edges in. The logic
# (trigger.cpp) talks to a GpioLine seam; everything libgpiod-1.6 specific is
# in gpiod_v1.cpp, so a libgpiod-2 backend is one sibling file.
if(TARGET PkgConfig::GPIOD)
  pirouette_component(NAME hal_gpiod
    SOURCES src/trigger.cpp src/gpiod_v1.cpp
    PUBLIC_LIBS hal
    PRIVATE_LIBS PkgConfig::GPIOD)
else()
  message(STATUS "hal_gpiod: libgpiod not found, GPIO trigger not built")
endif()
