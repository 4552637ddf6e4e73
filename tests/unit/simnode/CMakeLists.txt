# SPDX-License-Identifier: Apache-2.0
# gkplan-simworld as a real process on real Cyclone DDS (loopback), read and
# commanded by this test's own participants; `gkplan scenario --world-out`
# writes the world files.
add_executable(simnode_test simnode_test.cc)
target_link_libraries(simnode_test
  PRIVATE gkplan_simnode gkplan_simworld gkplan_dds gkplan_dds_image gkplan_convert
  GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(simnode_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(simnode_test PRIVATE
  GKPLAN_DDS_LOOPBACK_CONFIG="${GKPLAN_DDS_LOOPBACK_CONFIG}"
  GKPLAN_SIMWORLD_PATH="$<TARGET_FILE:gkplan-simworld>"
  GKPLAN_CLI_PATH="$<TARGET_FILE:gkplan>")
add_dependencies(simnode_test gkplan-simworld gkplan)
gtest_discover_tests(simnode_test DISCOVERY_TIMEOUT 60)
