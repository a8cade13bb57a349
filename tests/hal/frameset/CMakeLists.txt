# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_frameset)
  pirouette_add_test(NAME frameset_test
    SOURCES frameset_test.cpp
    LIBS hal_frameset)
  target_include_directories(frameset_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
endif()
