# SPDX-License-Identifier: Apache-2.0
if(TARGET tracker_mocap)
  pirouette_add_test(NAME mocap_reader_test SOURCES reader_test.cpp LIBS tracker_mocap)
  pirouette_add_test(NAME mocap_malformed_test SOURCES malformed_test.cpp LIBS tracker_mocap)
  pirouette_add_test(NAME mocap_retarget_test SOURCES retarget_test.cpp LIBS tracker_mocap)
endif()
