# SPDX-License-Identifier: Apache-2.0
# Load and soak (docs/reliability.md): `gkplan bench-server` with 64 clients
# against one real gkplan-server. The suite runs 30 s (GKPLAN_SOAK_SECONDS);
# the 10-minute run is the documented command.
set(GKPLAN_SOAK_SECONDS 30 CACHE STRING "Measured seconds of the soak test's load")
add_executable(soak_test soak_test.cc ${CMAKE_SOURCE_DIR}/tests/integration/server_process.cc)
target_include_directories(soak_test PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(soak_test PRIVATE GTest::gtest_main gkplan_warnings)
target_compile_definitions(soak_test PRIVATE
  GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>" GKPLAN_CLI_BIN="$<TARGET_FILE:gkplan>"
  GKPLAN_SOAK_REQUEST="${CMAKE_SOURCE_DIR}/tests/integration/recorded/drawer-lao.request.json"
  GKPLAN_SOAK_SECONDS=${GKPLAN_SOAK_SECONDS})
add_dependencies(soak_test gkplan-server gkplan)
gtest_discover_tests(soak_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS soak TIMEOUT 300 RUN_SERIAL TRUE)
