# SPDX-License-Identifier: Apache-2.0
# The perception node: NodeTracker in-process on SimWorld frames of every
# scenario, and `gkplan-perception node` as a real process on Cyclone DDS
# (loopback) fed by this test's writers, and by the real gkplan-simworld.
add_executable(percnode_tracker_test tracker_test.cc)
target_link_libraries(percnode_tracker_test
  PRIVATE gkplan_perception_node gkplan_simworld gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(percnode_tracker_test PRIVATE ${CMAKE_SOURCE_DIR})
gtest_discover_tests(percnode_tracker_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

add_executable(percnode_process_test node_process_test.cc)
target_link_libraries(percnode_process_test
  PRIVATE gkplan_dds gkplan_dds_image gkplan_simworld gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main
          gkplan_warnings)
target_include_directories(percnode_process_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(percnode_process_test PRIVATE
  GKPLAN_DDS_LOOPBACK_CONFIG="${GKPLAN_DDS_LOOPBACK_CONFIG}"
  GKPLAN_PERCEPTION_BIN="$<TARGET_FILE:gkplan-perception>"
  GKPLAN_SIMWORLD_BIN="$<TARGET_FILE:gkplan-simworld>")
add_dependencies(percnode_process_test gkplan-perception gkplan-simworld)
gtest_discover_tests(percnode_process_test DISCOVERY_TIMEOUT 60)

add_executable(percnode_min_tag_pixels_test min_tag_pixels_test.cc)
target_link_libraries(percnode_min_tag_pixels_test
  PRIVATE gkplan_perception_node gkplan_simworld GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(percnode_min_tag_pixels_test PRIVATE ${CMAKE_SOURCE_DIR})
gtest_discover_tests(percnode_min_tag_pixels_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
