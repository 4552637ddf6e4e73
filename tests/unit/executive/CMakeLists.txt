# SPDX-License-Identifier: Apache-2.0
# The executive (robot_bridge/executive): episodes in the in-process kinematic
# world with the in-process planner, the episode record and its pictures.
file(GLOB EXECUTIVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
list(REMOVE_ITEM EXECUTIVE_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/remote_planner_test.cc)
foreach(src ${EXECUTIVE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(executive_${name} ${src})
  target_link_libraries(executive_${name}
    PRIVATE gkplan_executive GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
  gtest_discover_tests(executive_${name} DISCOVERY_TIMEOUT 60)
endforeach()

# Through the real gkplan-server process on loopback (its process helper is the
# integration tests').
if(GKPLAN_BUILD_SERVER)
  add_executable(executive_remote_planner_test remote_planner_test.cc
    ${CMAKE_SOURCE_DIR}/tests/integration/server_process.cc)
  target_link_libraries(executive_remote_planner_test
    PRIVATE gkplan_executive_remote GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
  target_compile_definitions(executive_remote_planner_test PRIVATE GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>")
  add_dependencies(executive_remote_planner_test gkplan-server)
  gtest_discover_tests(executive_remote_planner_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 150)
endif()
