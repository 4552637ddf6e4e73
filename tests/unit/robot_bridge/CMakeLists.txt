# SPDX-License-Identifier: Apache-2.0
# robot_bridge: the DDS layer (real Cyclone DDS participants on loopback), the
# candidate-set packing, the image conversions and `gkplan topics` as a real
# process.
set(GKPLAN_DDS_TEST_DEFS GKPLAN_DDS_LOOPBACK_CONFIG="${GKPLAN_DDS_LOOPBACK_CONFIG}")

add_executable(robot_bridge_dds_test dds_topics_test.cc dds_participant_test.cc)
target_link_libraries(robot_bridge_dds_test
  PRIVATE gkplan_dds gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_compile_definitions(robot_bridge_dds_test PRIVATE ${GKPLAN_DDS_TEST_DEFS})
gtest_discover_tests(robot_bridge_dds_test DISCOVERY_TIMEOUT 60)

add_executable(robot_bridge_dds_candidates_test dds_candidates_test.cc)
target_link_libraries(robot_bridge_dds_candidates_test
  PRIVATE gkplan_dds gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(robot_bridge_dds_candidates_test DISCOVERY_TIMEOUT 60)

add_executable(robot_bridge_dds_image_test dds_image_test.cc)
target_link_libraries(robot_bridge_dds_image_test
  PRIVATE gkplan_dds_image GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(robot_bridge_dds_image_test DISCOVERY_TIMEOUT 60)

add_executable(robot_bridge_topics_cli_test topics_cli_test.cc)
target_link_libraries(robot_bridge_topics_cli_test
  PRIVATE gkplan_dds gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(robot_bridge_topics_cli_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(robot_bridge_topics_cli_test
  PRIVATE ${GKPLAN_DDS_TEST_DEFS} GKPLAN_CLI_PATH="$<TARGET_FILE:gkplan>")
add_dependencies(robot_bridge_topics_cli_test gkplan)
gtest_discover_tests(robot_bridge_topics_cli_test DISCOVERY_TIMEOUT 60)
