# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_replay)
  pirouette_add_test(NAME hal_replay_test SOURCES replay_test.cpp LIBS hal_replay hal_replay_writer hal_sim)
endif()
if(TARGET hal_replay AND TARGET OpenCV::host)
  pirouette_add_test(NAME hal_replay_robust_test SOURCES robust_test.cpp LIBS hal_replay OpenCV::host)
endif()
