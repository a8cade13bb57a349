# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_frameset)
  pirouette_add_test(NAME frameset_test
    SOURCES frameset_test.cpp
    LIBS hal_frameset)
  target_include_directories(frameset_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
endif()

# The whole hardware path (trigger -> cameras -> frame set -> CAN/OSC/candump
# sinks) over the fakes, with an allocation tripwire armed after start-up.
if(TARGET hal_frameset AND TARGET hal_v4l2 AND TARGET hal_gpiod AND TARGET hal_socketcan AND TARGET hal_udp)
  pirouette_add_test(NAME hw_noalloc_test
    SOURCES hw_noalloc_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2/fake_v4l2_device.cpp
    LIBS hal_frameset hal_v4l2 hal_gpiod hal_socketcan hal_udp common_testing)
  target_include_directories(hw_noalloc_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
endif()
