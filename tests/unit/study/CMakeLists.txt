# SPDX-License-Identifier: Apache-2.0
# The efficiency study (robot_bridge/study): the strategies as planners on the
# bundled scenarios, and a short study of whole episodes on the simulated world
# (Bullet truth, synthetic camera, real perception, the PR2 arm's reach).
add_executable(study_strategies_test strategies_test.cc)
target_link_libraries(study_strategies_test PRIVATE gkplan_study GTest::gmock GTest::gtest GTest::gtest_main
                      gkplan_warnings)
gtest_discover_tests(study_strategies_test DISCOVERY_TIMEOUT 60)

add_executable(study_test study_test.cc)
target_link_libraries(study_test PRIVATE gkplan_study GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_compile_definitions(study_test PRIVATE GKPLAN_PR2_ARM_URDF="${CMAKE_SOURCE_DIR}/deploy/robots/pr2_arm.urdf")
# One ctest test for the whole binary: the short study runs once, in
# SetUpTestSuite, and its checks share it (discovered tests would each run it).
add_test(NAME study_test COMMAND study_test)
set_tests_properties(study_test PROPERTIES TIMEOUT 900)

add_executable(study_model_test model_test.cc)
target_link_libraries(study_model_test PRIVATE gkplan_study GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(study_model_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
