# SPDX-License-Identifier: Apache-2.0
# One test executable per *_test.cc in this folder. gkplan_convert gives the
# tests convert::CheckPolicy (checked_plan.h); the core itself stays protobuf-free.
file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
# Label core; the target core_tests builds them all (the CI's asan step).
add_custom_target(core_tests)
foreach(src ${CORE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(core_${name} ${src})
  target_link_libraries(core_${name} PRIVATE gkplan_core gkplan_convert GTest::gtest GTest::gtest_main gkplan_warnings)
  target_compile_definitions(core_${name} PRIVATE GKPLAN_TEST_DATA="${GKPLAN_TEST_DATA}")
  gtest_discover_tests(core_${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
  add_dependencies(core_tests core_${name})
endforeach()
