# SPDX-License-Identifier: Apache-2.0
# The executive (robot_bridge/executive): episodes in the in-process kinematic
# world with the in-process planner, the episode record and its pictures.
file(GLOB EXECUTIVE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${EXECUTIVE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(executive_${name} ${src})
  target_link_libraries(executive_${name}
    PRIVATE gkplan_executive GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
  gtest_discover_tests(executive_${name} DISCOVERY_TIMEOUT 60)
endforeach()
