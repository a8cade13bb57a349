# SPDX-License-Identifier: Apache-2.0
# common_testing: test support shared by every component's tests. The
# allocation tripwire replaces the global operator new/delete and malloc, so
# only test binaries (pirouette_add_test/pirouette_add_bench) may link it:
# pirouette_check_layering() refuses any other target that does.
pirouette_component(NAME common_testing
  SOURCES src/alloc_tripwire.cpp
  PUBLIC_LIBS Eigen3::Eigen)
target_compile_definitions(common_testing PUBLIC EIGEN_RUNTIME_NO_MALLOC)
