# SPDX-License-Identifier: Apache-2.0
# The gkplan CLI, run as a real process, its policy summary and its policy drawing.
add_executable(client_cli_test cli_test.cc)
target_link_libraries(client_cli_test
  PRIVATE gkplan_proto gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_include_directories(client_cli_test PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(client_cli_test PRIVATE GKPLAN_CLI_PATH="$<TARGET_FILE:gkplan>")
add_dependencies(client_cli_test gkplan)
gtest_discover_tests(client_cli_test DISCOVERY_TIMEOUT 60)

add_executable(client_show_test show_test.cc)
target_link_libraries(client_show_test
  PRIVATE gkplan_client GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(client_show_test DISCOVERY_TIMEOUT 60)

add_executable(client_render_test render_test.cc)
target_link_libraries(client_render_test
  PRIVATE gkplan_client GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
target_compile_definitions(client_render_test PRIVATE GKPLAN_CLI_PATH="$<TARGET_FILE:gkplan>")
add_dependencies(client_render_test gkplan)
gtest_discover_tests(client_render_test DISCOVERY_TIMEOUT 60)
