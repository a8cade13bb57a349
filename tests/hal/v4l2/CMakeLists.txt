# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_v4l2)
  pirouette_add_test(NAME v4l2_camera_test
    SOURCES v4l2_camera_test.cpp fake_v4l2_device.cpp
    LIBS hal_v4l2)
endif()
