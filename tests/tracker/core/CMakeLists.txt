# SPDX-License-Identifier: Apache-2.0
foreach(t rng kl resample dynamics gp_mean particle_filter)
  pirouette_add_test(NAME core_${t}_test SOURCES ${t}_test.cpp LIBS tracker_core)
endforeach()
pirouette_add_test(NAME core_no_alloc_test SOURCES no_alloc_test.cpp
  LIBS tracker_core tracker_core_tripwire)
pirouette_add_test(NAME core_blob_scorer_test SOURCES blob_scorer_test.cpp LIBS tracker_core)
pirouette_add_test(NAME core_baselines_test SOURCES baselines_test.cpp LIBS tracker_core)
pirouette_add_test(NAME core_keypoint_scorer_test SOURCES keypoint_scorer_test.cpp LIBS tracker_core)
