# SPDX-License-Identifier: Apache-2.0
# libcamera camera (Debian 12: libcamera 0.0.3, API not stable): all
# libcamera types stay in the .cpp files behind hal::Camera.
if(TARGET PkgConfig::LIBCAMERA)
  pirouette_component(NAME hal_libcamera
    SOURCES src/manager.cpp src/camera.cpp
    PUBLIC_LIBS hal
    PRIVATE_LIBS PkgConfig::LIBCAMERA Threads::Threads)
else()
  message(STATUS "hal_libcamera: libcamera not found, libcamera camera not built")
endif()
