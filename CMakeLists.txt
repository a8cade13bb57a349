# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
project(pirouette VERSION 0.1.0 LANGUAGES C CXX)

# The architecture, readable from this file alone:
#   common   <- hal, tracker, image      (status, logging, rig calibration, math)
#   image    <- tracker_model             (model-image container: sections, CRC, SHA-256, Ed25519, A/B)
#   tracker  (runtime: body, evidence, model, core; host-only: mocap, learn)
#   hal      (interfaces + backends: sim, replay, v4l2, libcamera, gpiod, socketcan, udp)
#   firmware -> hal, tracker, image       (frame loop, composition roots, the `pirouette` CLI)
# tracker never links hal or firmware; hal knows nothing of tracking.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/toolchain/cmake)

option(PIROUETTE_HOST_TOOLS "Build host-only tools (mocap readers, training, renderer)" ON)
option(PIROUETTE_TESTS "Build the tests" ON)
option(PIROUETTE_BENCH "Build the benchmarks" ON)
option(PIROUETTE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(PIROUETTE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(PIROUETTE_CANARY "Add deliberately failing canary tests (proves failures fail CI)" OFF)

include(PirouetteHelpers)
include(PirouetteDeps)
# Fuzz builds: coverage feedback from every library the fuzz targets reach
# (tests/fuzz, tests/image, tests/tracker/mocap).
if(PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

if(PIROUETTE_TESTS)
  enable_testing()
endif()

add_subdirectory(common)
add_subdirectory(image)
add_subdirectory(hal)
add_subdirectory(tracker)
add_subdirectory(firmware)
if(PIROUETTE_TESTS)
  add_subdirectory(tests)
  if(PIROUETTE_CANARY)
    add_subdirectory(toolchain/canary)
  endif()
endif()

# The dependency rule (tracker never links hal or firmware, ...), checked on
# every configure: see pirouette_check_layering() in PirouetteHelpers.cmake.
pirouette_check_layering()

# Install rules and the Debian package of the box (docs/deployment.md).
include(PirouettePackage)
