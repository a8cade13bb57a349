# SPDX-License-Identifier: Apache-2.0
# The firmware frame loop (core engineer).
if(TARGET firmware_loop AND TARGET hal_sim)
  pirouette_add_test(NAME firmware_loop_test SOURCES loop_test.cpp LIBS firmware_loop hal_sim)
endif()
if(TARGET firmware_loop AND TARGET hal_sim)
  pirouette_add_test(NAME firmware_pipeline_test SOURCES pipeline_test.cpp LIBS firmware_loop hal_sim LABELS integration)
endif()
