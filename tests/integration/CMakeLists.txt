# SPDX-License-Identifier: Apache-2.0
# Integration tests: the real gkplan-server process on a free loopback port,
# talked to over gRPC, stopped with SIGTERM.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

# Client stubs of the standard health and reflection services (Debian ships
# the services in grpc++ but not their .proto files or generated headers).
set(STD_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/proto)
set(STD_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(STD_PROTOS grpc/health/v1/health grpc/reflection/v1alpha/reflection)
set(STD_GEN_SRCS)
foreach(proto ${STD_PROTOS})
  list(APPEND STD_GEN_SRCS ${STD_GEN_DIR}/${proto}.pb.cc ${STD_GEN_DIR}/${proto}.grpc.pb.cc)
endforeach()
file(MAKE_DIRECTORY ${STD_GEN_DIR})
add_custom_command(
  OUTPUT ${STD_GEN_SRCS}
  COMMAND protobuf::protoc --proto_path=${STD_PROTO_DIR} --cpp_out=${STD_GEN_DIR}
    --grpc_out=${STD_GEN_DIR} --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
    grpc/health/v1/health.proto grpc/reflection/v1alpha/reflection.proto
  DEPENDS ${STD_PROTO_DIR}/grpc/health/v1/health.proto
    ${STD_PROTO_DIR}/grpc/reflection/v1alpha/reflection.proto
  COMMENT "protoc grpc health and reflection client stubs")
add_library(gkplan_std_grpc_stubs STATIC ${STD_GEN_SRCS})
target_include_directories(gkplan_std_grpc_stubs SYSTEM PUBLIC ${STD_GEN_DIR})
target_link_libraries(gkplan_std_grpc_stubs PUBLIC protobuf::libprotobuf gRPC::grpc++)

add_executable(integration_test
  server_process.cc test_requests.cc service_test.cc security_test.cc replay_test.cc)
target_link_libraries(integration_test PRIVATE
  gkplan_client gkplan_convert gkplan_std_grpc_stubs GTest::gtest_main gkplan_warnings)
target_compile_definitions(integration_test PRIVATE
  GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>"
  GKPLAN_CLI_BIN="$<TARGET_FILE:gkplan>"
  GKPLAN_RECORDED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/recorded")
add_dependencies(integration_test gkplan-server gkplan)
# Per test [s]; sanitizer builds run 3-10 times slower (the 16 concurrent
# clients took over 150 s under ThreadSanitizer).
if(GKPLAN_SANITIZE)
  set(gkplan_integration_timeout 900)
else()
  set(gkplan_integration_timeout 150)
endif()
gtest_discover_tests(integration_test
  DISCOVERY_MODE PRE_TEST
  PROPERTIES LABELS integration TIMEOUT ${gkplan_integration_timeout})

# Faults (docs/reliability.md): malformed-request storm, cancels, killed
# clients, deadlines, SIGTERM under load.
set(GKPLAN_STORM_REQUESTS 100000 CACHE STRING "Malformed requests of the fault test's storm")
add_executable(integration_fault_test server_process.cc test_requests.cc fault_test.cc)
target_link_libraries(integration_fault_test PRIVATE gkplan_client gkplan_convert GTest::gtest_main gkplan_warnings)
target_compile_definitions(integration_fault_test PRIVATE
  GKPLAN_STORM_REQUESTS=${GKPLAN_STORM_REQUESTS}
  GKPLAN_SERVER_BIN="$<TARGET_FILE:gkplan-server>" GKPLAN_CLI_BIN="$<TARGET_FILE:gkplan>" GKPLAN_RECORDED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/recorded")
add_dependencies(integration_fault_test gkplan-server gkplan)
# The storm of 5 000 requests took over 600 s under ThreadSanitizer at load 8.
if(GKPLAN_SANITIZE)
  set(gkplan_fault_timeout 1800)
else()
  set(gkplan_fault_timeout 600)
endif()
gkplan_discover_tests(integration_fault_test DISCOVERY_MODE PRE_TEST LABELS integration fault TIMEOUT ${gkplan_fault_timeout})
