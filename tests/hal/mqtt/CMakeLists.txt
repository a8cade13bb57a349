# SPDX-License-Identifier: Apache-2.0
# Against a real mosquitto broker the test starts on 127.0.0.1, read back
# with mosquitto_sub (skipped, exit 77, where the broker is not installed).
if(TARGET hal_mqtt AND NOT CMAKE_CROSSCOMPILING)
  pirouette_add_test(NAME hal_mqtt_test SOURCES mqtt_test.cpp LIBS hal_mqtt LABELS integration NO_GTEST_MAIN)
endif()
