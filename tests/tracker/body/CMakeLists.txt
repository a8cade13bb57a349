# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME body_rotation_test SOURCES rotation_test.cpp LIBS tracker_body)
pirouette_add_test(NAME body_fk_test SOURCES fk_test.cpp LIBS tracker_body)
pirouette_add_test(NAME body_features_test SOURCES features_test.cpp LIBS tracker_body)
if(TARGET tracker_mocap)
  pirouette_add_test(NAME body_calibration_test SOURCES calibration_test.cpp LIBS tracker_body tracker_mocap)
endif()
