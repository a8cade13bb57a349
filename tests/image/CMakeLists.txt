# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME image_container_test SOURCES container_test.cpp LIBS image PkgConfig::SODIUM)

# libFuzzer target for the model loader (clang + -DPIROUETTE_FUZZ=ON only).
# `fuzz_model_loader -runs=N` is also a ctest smoke run (label fuzz).
if(PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND TARGET tracker_model)
  add_executable(fuzz_model_loader fuzz_model_loader.cpp)
  target_compile_options(fuzz_model_loader PRIVATE ${PIROUETTE_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_model_loader PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_model_loader PRIVATE tracker_model PkgConfig::SODIUM)
  set(_model_work ${CMAKE_CURRENT_BINARY_DIR}/corpus/fuzz_model_loader)
  file(MAKE_DIRECTORY ${_model_work})
  if(NOT TARGET fuzz)
    add_custom_target(fuzz)
  endif()
  add_dependencies(fuzz fuzz_model_loader)
  add_test(NAME fuzz_model_loader_smoke
    COMMAND fuzz_model_loader -runs=${PIROUETTE_FUZZ_RUNS} -max_total_time=${PIROUETTE_FUZZ_SECONDS} -seed=1 -max_len=16384 -timeout=10 ${_model_work}
      ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_model_loader)
  set_tests_properties(fuzz_model_loader_smoke PROPERTIES LABELS fuzz TIMEOUT 300)
endif()
