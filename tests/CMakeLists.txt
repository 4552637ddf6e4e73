# SPDX-License-Identifier: Apache-2.0
find_package(GTest REQUIRED)
include(GoogleTest)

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
