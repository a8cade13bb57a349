# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_libcamera)
  # What the host allows: the manager starts, a missing camera is a clear error.
  pirouette_add_test(NAME libcamera_manager_test
    SOURCES libcamera_manager_test.cpp
    LIBS hal_libcamera)
  target_include_directories(libcamera_manager_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
  # Needs a real camera: exits 77 (skipped) with the reason when there is none.
  pirouette_add_test(NAME libcamera_stream_test
    SOURCES libcamera_stream_test.cpp
    LIBS hal_libcamera
    NO_GTEST_MAIN)
  target_include_directories(libcamera_stream_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
endif()
