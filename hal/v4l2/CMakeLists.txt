# SPDX-License-Identifier: Apache-2.0
# V4L2 camera: mmap streaming behind a syscall seam (V4l2Io) so the host tests
# drive it with a fake device.
pirouette_component(NAME hal_v4l2
  SOURCES src/io.cpp src/camera.cpp src/yuyv.cpp
  PUBLIC_LIBS hal)
