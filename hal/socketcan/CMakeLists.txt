# SPDX-License-Identifier: Apache-2.0
# CAN pose output: encoder laid out by config/can/pirouette.dbc, a SocketCAN
# sink (non-blocking raw socket behind the CanIo seam) and a candump-log sink.
pirouette_component(NAME hal_socketcan
  SOURCES src/encoder.cpp src/can_io.cpp src/socketcan_sink.cpp src/candump_sink.cpp
  PUBLIC_LIBS hal hal_status)
