# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.22)
project(gkplan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GKPLAN_WERROR "Treat warnings as errors" OFF)
option(GKPLAN_BUILD_TESTS "Build the test suite" ON)
option(GKPLAN_BUILD_BENCH "Build the benchmarks" ON)
option(GKPLAN_BUILD_SERVER "Build gkplan-server" ON)
option(GKPLAN_BUILD_PERCEPTION "Build the perception library and node" ON)
# GKPLAN_SANITIZE and GKPLAN_FUZZ (presets asan, tsan, fuzz; docs/reliability.md).
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/Sanitizers.cmake)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Warnings for our own targets only; generated and third-party code is exempt.
add_library(gkplan_warnings INTERFACE)
target_compile_options(gkplan_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
# GCC 12 reports -Wrestrict on `"literal" + std::string` (GCC PR105651), a false positive.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(gkplan_warnings INTERFACE -Wno-restrict)
endif()
if(GKPLAN_WERROR)
  target_compile_options(gkplan_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

# Real recorded data for tests and benchmarks, inside the source tree.
set(GKPLAN_TEST_DATA "${CMAKE_SOURCE_DIR}/tests/data")

add_subdirectory(core)
add_subdirectory(bullet)
add_subdirectory(proto)
add_subdirectory(client)
if(GKPLAN_BUILD_SERVER)
  add_subdirectory(server)
endif()
if(GKPLAN_BUILD_PERCEPTION)
  add_subdirectory(perception)
endif()
add_subdirectory(robot_bridge)

if(GKPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
