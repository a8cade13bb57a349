# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME tracker_model_roundtrip_test SOURCES model_roundtrip_test.cpp LIBS tracker_model)
pirouette_add_test(NAME tracker_model_integrity_test SOURCES model_integrity_test.cpp
  LIBS tracker_model PkgConfig::SODIUM)
pirouette_add_test(NAME tracker_model_slots_test SOURCES model_slots_test.cpp
  LIBS tracker_model PkgConfig::SODIUM)
# tracker_core only for its limits.h (header): the loader's maxima are the tracker's.
pirouette_add_test(NAME tracker_model_ranges_test SOURCES model_ranges_test.cpp
  LIBS tracker_model tracker_core PkgConfig::SODIUM)
