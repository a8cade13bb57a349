# SPDX-License-Identifier: Apache-2.0
if(TARGET hal_udp)
  pirouette_add_test(NAME udp_osc_sink_test
    SOURCES osc_sink_test.cpp
    LIBS hal_udp)
  target_include_directories(udp_osc_sink_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
  # liblo (an independent OSC implementation) decodes what we send over
  # loopback; host only, the box never links it.
  if(TARGET PkgConfig::LIBLO AND NOT CMAKE_CROSSCOMPILING)
    pirouette_add_test(NAME udp_osc_liblo_test
      SOURCES osc_liblo_test.cpp
      LIBS hal_udp PkgConfig::LIBLO)
    target_include_directories(udp_osc_liblo_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../v4l2)
  endif()
endif()
