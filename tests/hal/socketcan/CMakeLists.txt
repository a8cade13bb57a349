# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_socketcan)
  pirouette_add_test(NAME socketcan_test
    SOURCES socketcan_test.cpp dbc_reader.cpp
    LIBS hal_socketcan)
  target_include_directories(socketcan_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
endif()
