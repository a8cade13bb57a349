# SPDX-License-Identifier: Apache-2.0
# UDP pose output: hand-written OSC encoder (liblo is host-only), native
# /pirouette schema or VMC protocol, unicast or multicast, non-blocking.
pirouette_component(NAME hal_udp
  SOURCES src/osc.cpp src/udp_io.cpp src/osc_sink.cpp
  PUBLIC_LIBS hal hal_status)
