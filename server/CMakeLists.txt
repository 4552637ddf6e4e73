# SPDX-License-Identifier: Apache-2.0
# gkplan-server: the gRPC planning service. Needs the protobuf/core boundary.
if(NOT TARGET gkplan_convert)
  message(STATUS "gkplan-server: skipped (proto/convert/convert.cc not present yet)")
  return()
endif()
find_package(gRPC CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)

add_library(gkplan_server STATIC server.cc executor.cc limits.cc auth.cc health_port.cc)
target_include_directories(gkplan_server PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_server
  PUBLIC gkplan_convert gRPC::grpc++
  PRIVATE gkplan_warnings gRPC::grpc++_reflection spdlog::spdlog)

add_executable(gkplan-server main.cc)
target_link_libraries(gkplan-server PRIVATE gkplan_server gkplan_bullet CLI11::CLI11 gkplan_warnings)
install(TARGETS gkplan-server RUNTIME DESTINATION bin)
