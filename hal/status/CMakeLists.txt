# SPDX-License-Identifier: Apache-2.0
# The health record's shared encoding (JSON), used by the MQTT, OSC and CAN
# status outputs.
pirouette_component(NAME hal_status
  SOURCES src/status_json.cpp
  PUBLIC_LIBS hal)
