# SPDX-License-Identifier: Apache-2.0
pirouette_add_test(NAME hal_sim_rig_test SOURCES rig_test.cpp LIBS common OpenCV::host)
pirouette_add_test(NAME hal_sim_render_test SOURCES render_test.cpp LIBS hal_sim OpenCV::host)
pirouette_add_test(NAME hal_sim_faults_test SOURCES faults_test.cpp LIBS hal_sim)
pirouette_add_test(NAME hal_sim_config_test SOURCES config_test.cpp LIBS hal_sim)
if(TARGET hal_frameset)
  pirouette_add_test(NAME hal_sim_frameset_test SOURCES frameset_test.cpp LIBS hal_sim hal_frameset)
endif()
