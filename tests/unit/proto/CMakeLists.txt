# SPDX-License-Identifier: Apache-2.0
# Tests of the protobuf <-> core boundary (proto/convert).
add_executable(proto_convert_test convert_test.cc)
target_link_libraries(proto_convert_test
  PRIVATE gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(proto_convert_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS proto)

add_executable(proto_policy_check_test policy_check_test.cc)
target_link_libraries(proto_policy_check_test
  PRIVATE gkplan_convert GTest::gmock GTest::gtest GTest::gtest_main gkplan_warnings)
gtest_discover_tests(proto_policy_check_test DISCOVERY_TIMEOUT 60 PROPERTIES LABELS proto)
