# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_replay)
  pirouette_add_test(NAME hal_replay_test SOURCES replay_test.cpp LIBS hal_replay hal_sim)
endif()
