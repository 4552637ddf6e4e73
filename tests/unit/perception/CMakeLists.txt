# SPDX-License-Identifier: Apache-2.0
add_executable(perception_test real_data_test.cc bad_input_test.cc candidates_test.cc)
target_link_libraries(perception_test PRIVATE gkplan_perception GTest::gtest_main gkplan_warnings)
target_compile_definitions(perception_test PRIVATE GKPLAN_TEST_DATA="${GKPLAN_TEST_DATA}")
gtest_discover_tests(perception_test DISCOVERY_TIMEOUT 60)

# The synthetic scenes need the bundled scenarios (core) and the camera.
add_executable(perception_synthetic_test synthetic_test.cc tracking_test.cc)
target_link_libraries(perception_synthetic_test PRIVATE gkplan_perception gkplan_simcamera
                      GTest::gtest_main gkplan_warnings)
gtest_discover_tests(perception_synthetic_test DISCOVERY_TIMEOUT 60)

# The real gkplan-perception binary on frames written to files.
add_executable(perception_cli_test cli_test.cc)
target_link_libraries(perception_cli_test PRIVATE gkplan_perception gkplan_perception_proto gkplan_simcamera
                      gkplan_convert GTest::gtest_main gkplan_warnings)
target_compile_definitions(perception_cli_test PRIVATE GKPLAN_PERCEPTION_BIN="$<TARGET_FILE:gkplan-perception>"
                           GKPLAN_TEST_DATA="${GKPLAN_TEST_DATA}")
add_dependencies(perception_cli_test gkplan-perception)
gtest_discover_tests(perception_cli_test DISCOVERY_TIMEOUT 60)

# Latched and locked candidates on the worlds' camera views and hand-built depth.
add_executable(perception_latch_test latch_candidates_test.cc)
target_link_libraries(perception_latch_test PRIVATE gkplan_perception gkplan_simcamera GTest::gtest_main gkplan_warnings)
gtest_discover_tests(perception_latch_test DISCOVERY_TIMEOUT 60)
