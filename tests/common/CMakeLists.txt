# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME common_status_test SOURCES status_test.cpp LIBS common)
pirouette_add_test(NAME common_log_test SOURCES log_test.cpp LIBS common)
pirouette_add_test(NAME common_config_reader_test SOURCES config_reader_test.cpp LIBS common)
if(TARGET OpenCV::host)
  pirouette_add_test(NAME common_rig_sanity_test SOURCES rig_sanity_test.cpp LIBS common OpenCV::host)
endif()
