# SPDX-License-Identifier: Apache-2.0
if(TARGET tracker_evidence)
  pirouette_add_test(NAME evidence_appearance_test SOURCES appearance_test.cpp LIBS tracker_evidence)
  pirouette_add_test(NAME evidence_silhouette_test SOURCES silhouette_test.cpp LIBS tracker_evidence)
  pirouette_add_test(NAME evidence_voxels_test SOURCES voxels_test.cpp LIBS tracker_evidence)
  pirouette_add_test(NAME evidence_fit_test SOURCES fit_test.cpp LIBS tracker_evidence)
  pirouette_add_test(NAME evidence_stage_test SOURCES evidence_stage_test.cpp LIBS tracker_evidence)
  pirouette_add_test(NAME evidence_noalloc_test SOURCES noalloc_test.cpp LIBS tracker_evidence)
endif()
