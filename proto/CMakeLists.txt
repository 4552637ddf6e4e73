# SPDX-License-Identifier: Apache-2.0
# gkplan_proto: generated messages and gRPC stubs of proto/gkplan/v1.
# gkplan_convert: the one place where protobuf and core types meet.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(GKPLAN_PROTO_SRC ${CMAKE_CURRENT_SOURCE_DIR}/gkplan/v1/gkplan.proto)
set(GKPLAN_WORLD_PROTO_SRC ${CMAKE_CURRENT_SOURCE_DIR}/gkplan/v1/world.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/gkplan/v1/episode.proto)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(GEN_SRCS
  ${GEN_DIR}/gkplan/v1/gkplan.pb.cc ${GEN_DIR}/gkplan/v1/gkplan.pb.h
  ${GEN_DIR}/gkplan/v1/gkplan.grpc.pb.cc ${GEN_DIR}/gkplan/v1/gkplan.grpc.pb.h)
set(GEN_WORLD_SRCS ${GEN_DIR}/gkplan/v1/world.pb.cc ${GEN_DIR}/gkplan/v1/world.pb.h
  ${GEN_DIR}/gkplan/v1/episode.pb.cc ${GEN_DIR}/gkplan/v1/episode.pb.h)
file(MAKE_DIRECTORY ${GEN_DIR})
add_custom_command(
  OUTPUT ${GEN_SRCS}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
    --cpp_out=${GEN_DIR}
    --grpc_out=${GEN_DIR}
    --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
    ${GKPLAN_PROTO_SRC}
  DEPENDS ${GKPLAN_PROTO_SRC}
  COMMENT "protoc gkplan/v1/gkplan.proto")
# The world file (docs/worlds.md) and the episode report: messages only, no service.
add_custom_command(
  OUTPUT ${GEN_WORLD_SRCS}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
    --cpp_out=${GEN_DIR}
    ${GKPLAN_WORLD_PROTO_SRC}
  DEPENDS ${GKPLAN_WORLD_PROTO_SRC} ${GKPLAN_PROTO_SRC}
  COMMENT "protoc gkplan/v1/world.proto gkplan/v1/episode.proto")

add_library(gkplan_proto STATIC ${GEN_SRCS} ${GEN_WORLD_SRCS})
target_include_directories(gkplan_proto SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(gkplan_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(gkplan_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(gkplan_convert STATIC convert/convert.cc convert/policy_check.cc convert/world.cc)
target_link_libraries(gkplan_convert PUBLIC gkplan_core gkplan_proto PRIVATE gkplan_warnings)
target_include_directories(gkplan_convert PUBLIC ${CMAKE_SOURCE_DIR})

# gkplan_dds_types: the DDS topic types of proto/dds.
add_subdirectory(dds)
