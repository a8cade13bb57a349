# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME body_rotation_test SOURCES rotation_test.cpp LIBS tracker_body)
pirouette_add_test(NAME body_fk_test SOURCES fk_test.cpp LIBS tracker_body)
pirouette_add_test(NAME body_features_test SOURCES features_test.cpp LIBS tracker_body)
