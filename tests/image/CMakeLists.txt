# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME image_container_test SOURCES container_test.cpp LIBS image PkgConfig::SODIUM)

# libFuzzer target for the model loader (clang + -DPIROUETTE_FUZZ=ON only).
# `fuzz_model_loader -runs=N` is also a ctest smoke run (label fuzz).
if(PIROUETTE_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND TARGET tracker_model)
  add_executable(fuzz_model_loader fuzz_model_loader.cpp)
  target_compile_options(fuzz_model_loader PRIVATE ${PIROUETTE_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_model_loader PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_model_loader PRIVATE tracker_model PkgConfig::SODIUM)
  add_test(NAME fuzz_model_loader_smoke
    COMMAND fuzz_model_loader -runs=20000 -seed=1 -max_len=16384)
  set_tests_properties(fuzz_model_loader_smoke PROPERTIES LABELS fuzz TIMEOUT 300)
endif()
