# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_gpiod)
  pirouette_add_test(NAME gpiod_trigger_test
    SOURCES gpiod_trigger_test.cpp
    LIBS hal_gpiod)
  target_include_directories(gpiod_trigger_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
endif()
