# SPDX-License-Identifier: Apache-2.0
# gkplan_bullet in real Bullet worlds: the mechanism, the BULLET SIM backend
# against the kinematic one on the bundled scenarios, and the backend registry.
add_executable(bullet_mechanism_world_test mechanism_world_test.cc)
target_link_libraries(bullet_mechanism_world_test PRIVATE gkplan_bullet GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(bullet_mechanism_world_test DISCOVERY_TIMEOUT 60)

add_executable(bullet_backends_test backends_test.cc)
target_link_libraries(bullet_backends_test
  PRIVATE gkplan_bullet gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(bullet_backends_test DISCOVERY_TIMEOUT 60)

# Deliberately without gkplan_bullet.
add_executable(bullet_unavailable_test unavailable_test.cc)
target_link_libraries(bullet_unavailable_test PRIVATE gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(bullet_unavailable_test DISCOVERY_TIMEOUT 60)

# The simulated world of gkplan-simworld (robot_bridge/simworld/world.h).
add_executable(bullet_simworld_world_test simworld_world_test.cc)
target_link_libraries(bullet_simworld_world_test
  PRIVATE gkplan_simworld gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
target_compile_definitions(bullet_simworld_world_test PRIVATE GKPLAN_DOCS_DIR="${CMAKE_SOURCE_DIR}/docs")
gtest_discover_tests(bullet_simworld_world_test DISCOVERY_TIMEOUT 60)

# World files and options.sim = BULLET through the real gkplan binary.
add_executable(bullet_world_cli_test world_cli_test.cc)
target_link_libraries(bullet_world_cli_test PRIVATE gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
target_compile_definitions(bullet_world_cli_test PRIVATE GKPLAN_CLI_PATH="$<TARGET_FILE:gkplan>")
add_dependencies(bullet_world_cli_test gkplan)
gtest_discover_tests(bullet_world_cli_test DISCOVERY_TIMEOUT 60)

# options.sim = BULLET through the real gkplan-server.
if(TARGET gkplan-server)
  add_executable(bullet_server_test bullet_server_test.cc ${CMAKE_SOURCE_DIR}/tests/integration/server_process.cc)
  target_link_libraries(bullet_server_test PRIVATE gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
  target_compile_definitions(bullet_server_test PRIVATE GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>")
  add_dependencies(bullet_server_test gkplan-server)
  gtest_discover_tests(bullet_server_test DISCOVERY_TIMEOUT 60)
endif()
