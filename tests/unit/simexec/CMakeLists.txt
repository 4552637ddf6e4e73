# SPDX-License-Identifier: Apache-2.0
# The executive on the simulated world (robot_bridge/executive/sim_world.h):
# the Bullet truth, the synthetic camera, the real marker detector and
# perception pipeline, the in-process planner and the PR2 arm's reachability.
add_executable(simexec_test sim_episode_test.cc sim_world_adapter_test.cc)
target_link_libraries(simexec_test PRIVATE gkplan_executive_sim gkplan_reach GTest::gmock GTest::gtest
                      GTest::gtest_main gkplan_warnings)
target_compile_definitions(simexec_test PRIVATE GKPLAN_PR2_ARM_URDF="${CMAKE_SOURCE_DIR}/deploy/robots/pr2_arm.urdf")
gtest_discover_tests(simexec_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Worlds perception does not explain, opened by fitting the mechanism from the
# observed motion (docs/fit.md).
add_executable(fitexec_test fit_episode_test.cc)
target_link_libraries(fitexec_test PRIVATE gkplan_executive_sim gkplan_reach GTest::gmock GTest::gtest
                      GTest::gtest_main gkplan_warnings)
target_compile_definitions(fitexec_test PRIVATE GKPLAN_PR2_ARM_URDF="${CMAKE_SOURCE_DIR}/deploy/robots/pr2_arm.urdf"
                                                GKPLAN_TEST_DATA="${GKPLAN_TEST_DATA}")
gtest_discover_tests(fitexec_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
