# SPDX-License-Identifier: Apache-2.0
# Canary tests: deliberate failures that prove a broken test fails the build.
# Two ways in:
#  - standalone (toolchain/check-failures-fail.sh): a tiny project built with the
#    same helpers and sanitizer flags as the real tree, under a minute;
#  - inside the tree with -DPIROUETTE_CANARY=ON, so `PIROUETTE_CANARY=1 .ci/run`
#    must exit non-zero end to end.
# Every canary but canary_control must FAIL; canary_control must pass (so a
# broken harness that fails everything is caught too).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(pirouette_canary LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  option(PIROUETTE_SANITIZE "ASan + UBSan" ON)
  list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/../cmake)
  include(PirouetteHelpers)
  find_package(GTest REQUIRED)
  enable_testing()
endif()

pirouette_add_test(NAME canary_control SOURCES control_test.cpp LABELS canary TIMEOUT 60)
pirouette_add_test(NAME canary_assert SOURCES assert_test.cpp LABELS canary TIMEOUT 60)
if(PIROUETTE_SANITIZE)
  pirouette_add_test(NAME canary_asan_use_after_free SOURCES asan_test.cpp LABELS canary TIMEOUT 60)
  pirouette_add_test(NAME canary_ubsan_overflow SOURCES ubsan_test.cpp LABELS canary TIMEOUT 60)
endif()
