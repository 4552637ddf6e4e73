# SPDX-License-Identifier: Apache-2.0
# The perception node: NodeTracker in-process on SimWorld frames of every
# scenario, and `gkplan-perception node` as a real process on Cyclone DDS
# (loopback) fed by this test's writers.
add_executable(percnode_tracker_test tracker_test.cc)
target_link_libraries(percnode_tracker_test
  PRIVATE gkplan_perception_node gkplan_simworld gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(percnode_tracker_test PRIVATE ${CMAKE_SOURCE_DIR})
gtest_discover_tests(percnode_tracker_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
