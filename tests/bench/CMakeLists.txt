# SPDX-License-Identifier: Apache-2.0
# Google Benchmark binaries, one per component. To add yours: put
# <component>_bench.cpp here and one block below,
#   if(TARGET <your_lib>)
#     pirouette_add_bench(NAME <component>_bench SOURCES <component>_bench.cpp LIBS <your_lib>)
#   endif()
# (guarded so the tree builds while components land).
# `cmake --build <dir> --target bench` builds them all. Each is also a ctest
# entry <name>_smoke with label `bench` (one very short run): CI smoke-runs them
# under ASan/UBSan (test preset host-asan-bench) to catch crashes, not to time.
# Numbers worth quoting come from Release: `cmake --workflow --preset host-release`,
# or run build/host-release/tests/bench/<name> directly. Benchmarks print
# numbers; they never assert on time. See docs/ci.md.

# The harness's own benchmark: the hot-path logging call, enabled and filtered.
pirouette_add_bench(NAME common_bench SOURCES common_bench.cpp LIBS common)

# Component benchmarks (one block each, below this line):
if(TARGET tracker_evidence AND TARGET firmware_sim_motion)
  pirouette_add_bench(NAME evidence_bench SOURCES evidence_bench.cpp LIBS tracker_evidence firmware_sim_motion)
endif()
if(TARGET tracker_core)
  pirouette_add_bench(NAME core_bench SOURCES core_bench.cpp LIBS tracker_core)
endif()
if(TARGET hal_sim)
  pirouette_add_bench(NAME sim_bench SOURCES sim_bench.cpp LIBS hal_sim)
endif()
if(TARGET tracker_body)
  pirouette_add_bench(NAME body_bench SOURCES body_bench.cpp LIBS tracker_body)
endif()
if(TARGET tracker_model)
  pirouette_add_bench(NAME model_bench SOURCES model_bench.cpp LIBS tracker_model)
endif()
if(TARGET tracker_learn)
  pirouette_add_bench(NAME learn_bench SOURCES learn_bench.cpp LIBS tracker_learn)
endif()
