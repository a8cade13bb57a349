# SPDX-License-Identifier: Apache-2.0
# One way to declare a component library, a test and a benchmark.

set(PIROUETTE_WARNINGS -Wall -Wextra -Wpedantic -Werror -Wshadow=local -Wno-psabi)

if(PIROUETTE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# pirouette_component(NAME <target> [SOURCES ...] [PUBLIC_LIBS ...] [PRIVATE_LIBS ...])
# A component's public headers live in <folder>/include; it is a STATIC library,
# or INTERFACE when it has no sources.
function(pirouette_component)
  cmake_parse_arguments(P "" "NAME" "SOURCES;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  if(P_SOURCES)
    add_library(${P_NAME} STATIC ${P_SOURCES})
    target_compile_options(${P_NAME} PRIVATE ${PIROUETTE_WARNINGS})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
      target_include_directories(${P_NAME} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
    endif()
    target_link_libraries(${P_NAME} PUBLIC ${P_PUBLIC_LIBS} PRIVATE ${P_PRIVATE_LIBS})
  else()
    add_library(${P_NAME} INTERFACE)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
      target_include_directories(${P_NAME} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    endif()
    target_link_libraries(${P_NAME} INTERFACE ${P_PUBLIC_LIBS})
  endif()
endfunction()

# pirouette_add_test(NAME <name> SOURCES ... [LIBS ...] [LABELS unit|integration|slow] [TIMEOUT s]
#                    [NO_GTEST_MAIN])
# One test binary = one ctest entry. A test that needs hardware the host lacks
# exits 77 and is reported as skipped (SKIP_RETURN_CODE), never as passed.
# Cross builds run the binary through CMAKE_CROSSCOMPILING_EMULATOR (qemu).
function(pirouette_add_test)
  cmake_parse_arguments(P "NO_GTEST_MAIN" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${P_NAME} ${P_SOURCES})
  target_compile_options(${P_NAME} PRIVATE ${PIROUETTE_WARNINGS})
  target_compile_definitions(${P_NAME} PRIVATE
    PIROUETTE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    PIROUETTE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(P_NO_GTEST_MAIN)
    target_link_libraries(${P_NAME} PRIVATE ${P_LIBS} GTest::gtest GTest::gmock)
  else()
    target_link_libraries(${P_NAME} PRIVATE ${P_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  endif()
  if(NOT P_LABELS)
    set(P_LABELS unit)
  endif()
  if(NOT P_TIMEOUT)
    set(P_TIMEOUT 300)
  endif()
  add_test(NAME ${P_NAME} COMMAND ${P_NAME})
  set_tests_properties(${P_NAME} PROPERTIES LABELS "${P_LABELS}" TIMEOUT ${P_TIMEOUT}
    SKIP_RETURN_CODE 77 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

# pirouette_add_bench(NAME <name> SOURCES ... [LIBS ...])
# Google Benchmark binaries; all of them hang off the `bench` target, and CI
# smoke-runs them (ctest label `bench`, one short repetition).
function(pirouette_add_bench)
  cmake_parse_arguments(P "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${P_NAME} ${P_SOURCES})
  target_compile_options(${P_NAME} PRIVATE ${PIROUETTE_WARNINGS})
  target_compile_definitions(${P_NAME} PRIVATE
    PIROUETTE_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    PIROUETTE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_libraries(${P_NAME} PRIVATE ${P_LIBS} benchmark::benchmark)
  add_dependencies(bench ${P_NAME})
  add_test(NAME ${P_NAME}_smoke COMMAND ${P_NAME} --benchmark_min_time=0.01)
  set_tests_properties(${P_NAME}_smoke PROPERTIES LABELS bench TIMEOUT 300)
endfunction()

# Adds each listed sub-folder that has a CMakeLists.txt (components grow in
# parallel; a folder joins the build when it has one).
function(pirouette_subdirs)
  foreach(d ${ARGN})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
      add_subdirectory(${d})
    endif()
  endforeach()
endfunction()
