# SPDX-License-Identifier: Apache-2.0
# Finds third-party libraries once, as imported targets, for host and cross builds.
# Cross builds use Debian multi-arch -dev packages (see toolchain/*.cmake).

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

# OpenCV: the box only links core + imgproc (multi-arch co-installable); host
# tools may use the full set. Debian ships no arm64 OpenCVConfig.cmake, so the
# two runtime modules are found by hand.
# cvconfig.h is per architecture (/usr/include/<triplet>/opencv4), the rest is
# shared (/usr/include/opencv4); CMAKE_LIBRARY_ARCHITECTURE picks the right one.
find_path(OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_path(OPENCV_ARCH_INCLUDE_DIR opencv2/cvconfig.h PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_CORE_LIB opencv_core REQUIRED)
find_library(OPENCV_IMGPROC_LIB opencv_imgproc REQUIRED)
add_library(pirouette_opencv_runtime INTERFACE)
target_include_directories(pirouette_opencv_runtime SYSTEM INTERFACE
  ${OPENCV_ARCH_INCLUDE_DIR} ${OPENCV_INCLUDE_DIR})
target_link_libraries(pirouette_opencv_runtime INTERFACE ${OPENCV_CORE_LIB} ${OPENCV_IMGPROC_LIB})
add_library(OpenCV::runtime ALIAS pirouette_opencv_runtime)

if(PIROUETTE_HOST_TOOLS)
  find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
  add_library(pirouette_opencv_host INTERFACE)
  target_include_directories(pirouette_opencv_host SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(pirouette_opencv_host INTERFACE ${OpenCV_LIBS})
  add_library(OpenCV::host ALIAS pirouette_opencv_host)
endif()

pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
pkg_check_modules(GPIOD IMPORTED_TARGET libgpiod)
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
pkg_check_modules(MOSQUITTO IMPORTED_TARGET libmosquitto)
# libspng: the replay board's PNG decoder, the one decoder on every build
# (OpenCV imgcodecs is not co-installable for the cross targets).
pkg_check_modules(SPNG IMPORTED_TARGET spng)
if(PIROUETTE_HOST_TOOLS)
  pkg_check_modules(LIBLO IMPORTED_TARGET liblo)
endif()

if(PIROUETTE_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PIROUETTE_BENCH)
  find_package(benchmark REQUIRED)
  add_custom_target(bench)
endif()

# A cross build must never link a host (x86_64) library: fail at configure time
# with the offending path rather than at link time with "file in wrong format".
if(CMAKE_CROSSCOMPILING)
  foreach(lib OPENCV_CORE_LIB OPENCV_IMGPROC_LIB SODIUM_LINK_LIBRARIES GPIOD_LINK_LIBRARIES
      LIBCAMERA_LINK_LIBRARIES MOSQUITTO_LINK_LIBRARIES SPNG_LINK_LIBRARIES GTEST_LIBRARY benchmark_DIR GTest_DIR)
    foreach(path ${${lib}})
      if(path MATCHES "x86_64-linux-gnu")
        message(FATAL_ERROR "cross build (${CMAKE_LIBRARY_ARCHITECTURE}) picked a host library: ${lib}=${path}")
      endif()
    endforeach()
  endforeach()
endif()
