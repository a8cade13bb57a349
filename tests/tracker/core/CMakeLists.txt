# SPDX-License-Identifier: Apache-2.0
foreach(t rng resample dynamics gp_mean particle_filter refine heading_monitor model_fit_monitor golden)
  pirouette_add_test(NAME core_${t}_test SOURCES ${t}_test.cpp LIBS tracker_core)
endforeach()
# Monte-Carlo KL checks: as many samples as each tolerance needs (5,000 to
# 20,000 per case, fixed seeds).
pirouette_add_test(NAME core_kl_test SOURCES kl_test.cpp LIBS tracker_core)
# The 2,000-frame no-allocation run (every path of a frame taken, checked).
pirouette_add_test(NAME core_no_alloc_test SOURCES no_alloc_test.cpp
  LIBS tracker_core common_testing LABELS slow)
pirouette_add_test(NAME core_blob_scorer_test SOURCES blob_scorer_test.cpp LIBS tracker_core)
pirouette_add_test(NAME core_baselines_test SOURCES baselines_test.cpp LIBS tracker_core)
pirouette_add_test(NAME core_keypoint_scorer_test SOURCES keypoint_scorer_test.cpp LIBS tracker_core)
