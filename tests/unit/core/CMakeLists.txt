# SPDX-License-Identifier: Apache-2.0
# One test executable per *_test.cc in this folder. gkplan_convert gives the
# tests convert::CheckPolicy (checked_plan.h); the core itself stays protobuf-free.
file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${CORE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(core_${name} ${src})
  target_link_libraries(core_${name} PRIVATE gkplan_core gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
  gtest_discover_tests(core_${name} DISCOVERY_TIMEOUT 60)
endforeach()
