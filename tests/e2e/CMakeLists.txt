# SPDX-License-Identifier: Apache-2.0
# End-to-end tests (docs/episode.md): the real processes — gkplan-server,
# gkplan-bridge, gkplan episode — over Cyclone DDS on loopback. Label e2e:
# `ctest --test-dir build -L e2e`.
add_library(gkplan_e2e_support STATIC process.cc standin.cc)
target_include_directories(gkplan_e2e_support PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_e2e_support PUBLIC gkplan_simworld gkplan_dds gkplan_convert PRIVATE gkplan_warnings)

set(GKPLAN_E2E_DEFS GKPLAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>"
  GKPLAN_BRIDGE_BIN="$<TARGET_FILE:gkplan-bridge>" GKPLAN_CLI_BIN="$<TARGET_FILE:gkplan>"
  GKPLAN_BIN_DIR="$<TARGET_FILE_DIR:gkplan>")

add_executable(e2e_bridge_test bridge_test.cc)
target_link_libraries(e2e_bridge_test PRIVATE gkplan_e2e_support GTest::gmock GTest::gtest GTest::gtest_main
  gkplan_warnings)
target_compile_definitions(e2e_bridge_test PRIVATE ${GKPLAN_E2E_DEFS})
add_dependencies(e2e_bridge_test gkplan-server gkplan-bridge)
gtest_discover_tests(e2e_bridge_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS e2e TIMEOUT 400)

# `gkplan episode`: its bad-input tests always; the whole episodes once
# gkplan-simworld and gkplan-perception exist.
add_executable(e2e_episode_test episode_test.cc)
target_link_libraries(e2e_episode_test PRIVATE gkplan_e2e_support GTest::gmock GTest::gtest GTest::gtest_main
  gkplan_warnings)
target_compile_definitions(e2e_episode_test PRIVATE ${GKPLAN_E2E_DEFS})
add_dependencies(e2e_episode_test gkplan gkplan-server gkplan-bridge)
if(TARGET gkplan-simworld AND TARGET gkplan-perception AND EXISTS ${CMAKE_SOURCE_DIR}/perception/node.cc)
  target_compile_definitions(e2e_episode_test PRIVATE GKPLAN_E2E_HAVE_NODES)
  add_dependencies(e2e_episode_test gkplan-simworld gkplan-perception)
endif()
gtest_discover_tests(e2e_episode_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS e2e TIMEOUT 600)

# DdsWorld over real DDS in one process.
add_executable(e2e_dds_world_test dds_world_test.cc)
target_link_libraries(e2e_dds_world_test PRIVATE gkplan_bridge gkplan_e2e_support GTest::gmock GTest::gtest
  GTest::gtest_main gkplan_warnings)
target_compile_definitions(e2e_dds_world_test PRIVATE ${GKPLAN_E2E_DEFS})
gtest_discover_tests(e2e_dds_world_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS e2e TIMEOUT 120)

# Robot-side faults on DDS (docs/reliability.md).
add_executable(e2e_dds_fault_test dds_fault_test.cc)
target_link_libraries(e2e_dds_fault_test PRIVATE gkplan_e2e_support GTest::gmock GTest::gtest GTest::gtest_main
  gkplan_warnings)
target_compile_definitions(e2e_dds_fault_test PRIVATE ${GKPLAN_E2E_DEFS})
add_dependencies(e2e_dds_fault_test gkplan-server gkplan-bridge)
gkplan_discover_tests(e2e_dds_fault_test DISCOVERY_TIMEOUT 60 LABELS e2e fault TIMEOUT 600)
# Robot-side faults with the real nodes: the perception node restarted, bad
# camera frames (docs/reliability.md).
if(TARGET gkplan-simworld AND TARGET gkplan-perception AND EXISTS ${CMAKE_SOURCE_DIR}/perception/node.cc)
  add_executable(e2e_node_fault_test node_fault_test.cc)
  target_link_libraries(e2e_node_fault_test PRIVATE gkplan_e2e_support gkplan_dds_image GTest::gmock GTest::gtest
    GTest::gtest_main gkplan_warnings)
  target_compile_definitions(e2e_node_fault_test PRIVATE ${GKPLAN_E2E_DEFS})
  add_dependencies(e2e_node_fault_test gkplan-server gkplan-bridge gkplan-simworld gkplan-perception)
  gkplan_discover_tests(e2e_node_fault_test DISCOVERY_TIMEOUT 60 LABELS e2e fault TIMEOUT 600)
endif()
