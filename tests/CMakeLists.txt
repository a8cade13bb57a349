# SPDX-License-Identifier: Apache-2.0
# One folder per component: tests/<component>/, one file per unit.
# Every fuzz smoke run (label fuzz, tests/fuzz/CMakeLists.txt): a fixed number
# of inputs from a fixed seed, capped in time.
set(PIROUETTE_FUZZ_RUNS 3000 CACHE STRING "Inputs each fuzz smoke run (ctest label fuzz) executes")
set(PIROUETTE_FUZZ_SECONDS 120 CACHE STRING "Cap in seconds of each fuzz smoke run")
pirouette_subdirs(common image hal tracker firmware fuzz)
if(PIROUETTE_BENCH)
  pirouette_subdirs(bench)
endif()
