# SPDX-License-Identifier: Apache-2.0
# The arm model, its reachability and the default PR2 stance, on the real URDF
# in deploy/robots/.
add_executable(reach_test arm_model_test.cc arm_reachability_test.cc scenarios_reach_test.cc)
target_link_libraries(reach_test PRIVATE gkplan_reach GTest::gtest_main gkplan_warnings)
target_compile_definitions(reach_test PRIVATE GKPLAN_PR2_ARM_URDF="${CMAKE_SOURCE_DIR}/deploy/robots/pr2_arm.urdf")
gtest_discover_tests(reach_test DISCOVERY_TIMEOUT 60)
