# SPDX-License-Identifier: Apache-2.0
# hal: small interfaces (include/) + sibling backends, one folder and one target each.
pirouette_component(NAME hal PUBLIC_LIBS common)
pirouette_subdirs(sim replay v4l2 libcamera gpiod socketcan udp frameset status mqtt)
