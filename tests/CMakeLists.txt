# SPDX-License-Identifier: Apache-2.0
find_package(GTest REQUIRED)
include(GoogleTest)

# gkplan_discover_tests(TARGET LABELS l... TIMEOUT s [args of gtest_discover_tests...]):
# gtest_discover_tests with more than one label. CMake 3.25's discovery
# flattens its PROPERTIES into one list, so `LABELS "a;b" TIMEOUT s` reaches
# set_tests_properties as `LABELS a b TIMEOUT s` (label a, a property named b
# set to TIMEOUT, no timeout). The labels and the timeout are set instead by
# a script CTest runs after the discovered tests' own.
function(gkplan_discover_tests target)
  cmake_parse_arguments(arg "" "TIMEOUT" "LABELS" ${ARGN})
  if(NOT arg_LABELS OR NOT arg_TIMEOUT)
    message(FATAL_ERROR "gkplan_discover_tests(${target}): LABELS and TIMEOUT are required")
  endif()
  gtest_discover_tests(${target} ${arg_UNPARSED_ARGUMENTS} TEST_LIST ${target}_TESTS)
  list(JOIN arg_LABELS ";" labels)
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${target}_properties.cmake")
  file(WRITE "${script}"
    "foreach(test IN LISTS ${target}_TESTS)\n"
    "  set_tests_properties(\"\${test}\" PROPERTIES LABELS \"${labels}\" TIMEOUT ${arg_TIMEOUT})\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
endfunction()

# Every test subtree, listed by name: a subtree that goes missing is a
# configure error, never a silently smaller suite.
set(GKPLAN_TEST_SUBDIRS unit/core unit/proto unit/client unit/robot_bridge unit/reach unit/bullet
  unit/executive unit/simnode unit/fit)
if(GKPLAN_BUILD_SERVER)
  list(APPEND GKPLAN_TEST_SUBDIRS e2e)
endif()
if(GKPLAN_BUILD_SERVER)
  list(APPEND GKPLAN_TEST_SUBDIRS integration)
endif()
if(GKPLAN_BUILD_SERVER)
  # deploy: nginx and replicas on loopback, manifests parsed (ctest -L deploy).
  list(APPEND GKPLAN_TEST_SUBDIRS deploy)
endif()
if(GKPLAN_BUILD_PERCEPTION)
  # unit/simexec: the executive on the simulated world, observed through perception.
  # unit/percnode: `gkplan-perception node` on DDS.
  list(APPEND GKPLAN_TEST_SUBDIRS unit/perception unit/simexec unit/percnode)
  # unit/study: the efficiency study (robot_bridge/study).
  list(APPEND GKPLAN_TEST_SUBDIRS unit/study)
endif()
if(GKPLAN_BUILD_SERVER)
  # fuzz: libFuzzer targets (preset fuzz) or their corpus replay; soak: 64
  # clients for 30 s (docs/reliability.md).
  list(APPEND GKPLAN_TEST_SUBDIRS fuzz soak)
endif()
foreach(dir IN LISTS GKPLAN_TEST_SUBDIRS)
  add_subdirectory(${dir})
endforeach()
if(GKPLAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(GKPLAN_BUILD_SERVER)
  # What the CI's asan step builds (build preset asan-ci, labels core, proto,
  # integration; docs/reliability.md): the core, the protobuf boundary and the
  # server with its integration and fault tests, not the robot side.
  add_custom_target(gkplan_asan_ci_targets)
  add_dependencies(gkplan_asan_ci_targets core_tests proto_convert_test proto_policy_check_test
    integration_test integration_fault_test gkplan-server gkplan)
endif()
