# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets for every parser of outside input that has no fuzzer next
# to its own tests (model image: tests/image, mocap BVH/ASF/AMC:
# tests/tracker/mocap). clang + -DPIROUETTE_FUZZ=ON only; built by the `fuzz`
# target. Each is a ctest run (label fuzz) of a fixed number of inputs from a
# fixed seed, starting from its seed corpus in corpus/<name>/ (read only: new
# inputs go to the build tree), so a given binary fuzzes the same inputs on
# every machine and a CI run cannot turn red by luck; the time cap only stops
# a run on a machine far slower than this one. Longer runs: docs/ci.md.
# toolchain/test.sh runs them all (the fuzz step).
if(NOT (PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang"))
  return()
endif()
if(NOT TARGET fuzz)
  add_custom_target(fuzz)
endif()

# pirouette_fuzz(NAME n SOURCES ... LIBS ... [INCLUDES ...])
function(pirouette_fuzz)
  cmake_parse_arguments(F "" "NAME" "SOURCES;LIBS;INCLUDES" ${ARGN})
  foreach(lib ${F_LIBS})
    if(NOT TARGET ${lib})
      message(STATUS "fuzz: ${F_NAME} left out (no ${lib} in this build)")
      return()
    endif()
  endforeach()
  add_executable(${F_NAME} ${F_SOURCES})
  target_compile_options(${F_NAME} PRIVATE ${PIROUETTE_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_include_directories(${F_NAME} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${F_INCLUDES})
  target_link_libraries(${F_NAME} PRIVATE ${F_LIBS})
  add_dependencies(fuzz ${F_NAME})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/corpus/${F_NAME})
  file(MAKE_DIRECTORY ${work})
  add_test(NAME ${F_NAME}_smoke
    COMMAND ${F_NAME} -runs=${PIROUETTE_FUZZ_RUNS} -max_total_time=${PIROUETTE_FUZZ_SECONDS} -seed=1 -max_len=8192 -timeout=10
      -rss_limit_mb=2048 ${work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${F_NAME})
  set_tests_properties(${F_NAME}_smoke PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

pirouette_fuzz(NAME fuzz_rig SOURCES fuzz_rig.cpp LIBS common)
pirouette_fuzz(NAME fuzz_recording SOURCES fuzz_recording.cpp LIBS hal_replay common)
pirouette_fuzz(NAME fuzz_keypoints
  SOURCES fuzz_keypoints.cpp ${PROJECT_SOURCE_DIR}/firmware/cli/track_keypoints.cpp
  LIBS hal_replay tracker_body INCLUDES ${PROJECT_SOURCE_DIR}/firmware)
pirouette_fuzz(NAME fuzz_firmware_config
  SOURCES fuzz_firmware_config.cpp ${PROJECT_SOURCE_DIR}/firmware/config.cpp
  LIBS common OpenCV::runtime INCLUDES ${PROJECT_SOURCE_DIR}/firmware)
pirouette_fuzz(NAME fuzz_train_config
  SOURCES fuzz_train_config.cpp ${PROJECT_SOURCE_DIR}/tracker/learn/src/config.cpp
  LIBS tracker_body tracker_mocap OpenCV::host
  INCLUDES ${PROJECT_SOURCE_DIR}/tracker/learn/include)
# The pose encoders (inputs: any pose the tracker could produce, and names).
pirouette_fuzz(NAME fuzz_osc_encoder SOURCES fuzz_osc_encoder.cpp LIBS hal_udp)
pirouette_fuzz(NAME fuzz_can_encoder SOURCES fuzz_can_encoder.cpp LIBS hal_socketcan)
