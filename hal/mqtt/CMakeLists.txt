# SPDX-License-Identifier: Apache-2.0
# Fleet status over MQTT (libmosquitto): retained JSON status, last will,
# command topic. Built where libmosquitto's -dev package is installed.
if(TARGET PkgConfig::MOSQUITTO)
  pirouette_component(NAME hal_mqtt
    SOURCES src/mqtt_status.cpp
    PUBLIC_LIBS hal_status
    PRIVATE_LIBS PkgConfig::MOSQUITTO)
endif()
