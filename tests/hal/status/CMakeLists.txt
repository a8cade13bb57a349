# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_status)
  pirouette_add_test(NAME hal_status_json_test SOURCES status_json_test.cpp LIBS hal_status)
endif()
