# SPDX-License-Identifier: Apache-2.0
# hal_mocks: header-only GMock mocks of Camera, Trigger, Clock, PoseSink (+ FakeClock).
add_library(hal_mocks INTERFACE)
target_include_directories(hal_mocks INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hal_mocks INTERFACE hal GTest::gmock)

pirouette_add_test(NAME hal_mocks_test SOURCES mocks_test.cpp LIBS hal_mocks)
