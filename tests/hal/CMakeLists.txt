# SPDX-License-Identifier: Apache-2.0
pirouette_subdirs(mocks sim replay v4l2 libcamera gpiod socketcan udp frameset status mqtt)
