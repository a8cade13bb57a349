# SPDX-License-Identifier: Apache-2.0
# The firmware frame loop (core engineer).
if(TARGET firmware_loop AND TARGET hal_sim)
  pirouette_add_test(NAME firmware_loop_test SOURCES loop_test.cpp LIBS firmware_loop hal_sim)
endif()
if(TARGET firmware_loop AND TARGET hal_sim)
  pirouette_add_test(NAME firmware_pipeline_test SOURCES pipeline_test.cpp LIBS firmware_loop hal_sim LABELS integration)
endif()
if(TARGET firmware_loop AND TARGET firmware_sim_motion)
  pirouette_add_test(NAME firmware_heading_check_test SOURCES heading_check_test.cpp
    LIBS firmware_loop firmware_sim_motion LABELS slow)
endif()
# Firmware integration: config, board roots, `pirouette run` (firmware_board).
if(TARGET firmware_board)
  pirouette_add_test(NAME firmware_config_test SOURCES config_test.cpp LIBS firmware_board)
endif()
if(TARGET firmware_board AND TARGET hal_sim)
  pirouette_add_test(NAME firmware_board_test
    SOURCES board_test.cpp ../hal/v4l2/fake_v4l2_device.cpp
    LIBS firmware_board hal_sim)
endif()
if(TARGET firmware_board_sim)
  pirouette_add_test(NAME firmware_run_test SOURCES run_test.cpp LIBS firmware_board_sim hal_replay OpenCV::host LABELS integration)
endif()
# `pirouette track / track2d / bench` from the command line (host: the
# commands need the mocap readers and the simulator's renderer).
if(TARGET pirouette AND TARGET firmware_loop AND TARGET hal_replay AND TARGET firmware_sim_motion
   AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME firmware_cli_track_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_track_test.sh $<TARGET_FILE:pirouette> ${PROJECT_SOURCE_DIR})
  math(EXPR _cli_timeout "120 * ${PIROUETTE_TEST_TIMEOUT_SCALE}")
  set_tests_properties(firmware_cli_track_test PROPERTIES LABELS integration TIMEOUT ${_cli_timeout})
endif()
# The simulated subject from mocap (segments, placement, feet).
if(TARGET firmware_sim_motion)
  pirouette_add_test(NAME firmware_sim_motion_test SOURCES sim_motion_test.cpp LIBS firmware_sim_motion)
endif()
# `pirouette sim render --start/--offset-mm` and `pirouette bench suite` (trains a tiny model).
if(TARGET pirouette AND TARGET firmware_loop AND TARGET hal_replay AND TARGET firmware_sim_motion
   AND TARGET tracker_learn AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME firmware_cli_suite_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_suite_test.sh $<TARGET_FILE:pirouette> ${PROJECT_SOURCE_DIR})
  math(EXPR _cli_suite_timeout "600 * ${PIROUETTE_TEST_TIMEOUT_SCALE}")
  set_tests_properties(firmware_cli_suite_test PROPERTIES LABELS integration TIMEOUT ${_cli_suite_timeout})
endif()
