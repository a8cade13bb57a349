# SPDX-License-Identifier: Apache-2.0
if(TARGET tracker_mocap)
  pirouette_add_test(NAME mocap_reader_test SOURCES reader_test.cpp LIBS tracker_mocap)
  pirouette_add_test(NAME mocap_malformed_test SOURCES malformed_test.cpp LIBS tracker_mocap)
  pirouette_add_test(NAME mocap_retarget_test SOURCES retarget_test.cpp LIBS tracker_mocap)
endif()

# libFuzzer target for the readers (clang + -DPIROUETTE_FUZZ=ON only); a short
# run is a ctest smoke test (label fuzz).
if(PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND TARGET tracker_mocap)
  add_executable(fuzz_mocap_reader fuzz_mocap_reader.cpp)
  target_compile_options(fuzz_mocap_reader PRIVATE ${PIROUETTE_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_mocap_reader PRIVATE -fsanitize=fuzzer,address,undefined)
  if(COMMAND _pirouette_test_paths)
    _pirouette_test_paths(fuzz_mocap_reader)
  else()
    target_compile_definitions(fuzz_mocap_reader PRIVATE PIROUETTE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  endif()
  target_link_libraries(fuzz_mocap_reader PRIVATE tracker_mocap)
  # Bounded by time, from the seed corpus in tests/fuzz/corpus (new inputs
  # go to the build tree); part of the `fuzz` target and toolchain/test.sh.
  set(_mocap_work ${CMAKE_CURRENT_BINARY_DIR}/corpus/fuzz_mocap_reader)
  file(MAKE_DIRECTORY ${_mocap_work})
  if(NOT TARGET fuzz)
    add_custom_target(fuzz)
  endif()
  add_dependencies(fuzz fuzz_mocap_reader)
  add_test(NAME fuzz_mocap_reader_smoke COMMAND fuzz_mocap_reader -runs=${PIROUETTE_FUZZ_RUNS} -max_total_time=${PIROUETTE_FUZZ_SECONDS} -seed=1 -max_len=8192
    -timeout=10 ${_mocap_work} ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_mocap_reader)
  set_tests_properties(fuzz_mocap_reader_smoke PROPERTIES LABELS fuzz TIMEOUT 300)
endif()
