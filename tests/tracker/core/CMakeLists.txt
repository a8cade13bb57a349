# SPDX-License-Identifier: Apache-2.0
foreach(t rng resample dynamics gp_mean particle_filter refine heading_monitor model_fit_monitor)
  pirouette_add_test(NAME core_${t}_test SOURCES ${t}_test.cpp LIBS tracker_core)
endforeach()
# Monte-Carlo KL checks (100k samples per case) and the 10,000-frame
# no-allocation run: ~1 s and ~3 s in Release, minutes under ASan Debug.
pirouette_add_test(NAME core_kl_test SOURCES kl_test.cpp LIBS tracker_core LABELS slow)
pirouette_add_test(NAME core_no_alloc_test SOURCES no_alloc_test.cpp
  LIBS tracker_core common_testing LABELS slow)
pirouette_add_test(NAME core_blob_scorer_test SOURCES blob_scorer_test.cpp LIBS tracker_core)
pirouette_add_test(NAME core_baselines_test SOURCES baselines_test.cpp LIBS tracker_core)
pirouette_add_test(NAME core_keypoint_scorer_test SOURCES keypoint_scorer_test.cpp LIBS tracker_core)
