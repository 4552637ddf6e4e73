# SPDX-License-Identifier: Apache-2.0
# core/fit: articulation models fitted to real (TUM articulation) and
# synthetic tracks, and `gkplan fit-model` run as a real process.
add_executable(fit_test fit_test.cc fit_cli_test.cc)
target_link_libraries(fit_test PRIVATE gkplan_core gkplan_proto GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(fit_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(fit_test PRIVATE GKPLAN_TEST_DATA="${GKPLAN_TEST_DATA}"
                                            GKPLAN_CLI_PATH="$<TARGET_FILE:gkplan>")
add_dependencies(fit_test gkplan)
gtest_discover_tests(fit_test DISCOVERY_TIMEOUT 60)
