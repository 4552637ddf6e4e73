# SPDX-License-Identifier: Apache-2.0
# libgkplan_core: GK-Graph, simulator, belief MDP, solvers, belief update,
# scenarios. Eigen and header-only Boost Graph (the vertex graph's spanning tree):
# no I/O, no network, no protobuf.
file(GLOB_RECURSE CORE_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(gkplan_core STATIC ${CORE_SRCS})
target_include_directories(gkplan_core PUBLIC ${CMAKE_SOURCE_DIR})
find_package(Boost REQUIRED)
target_link_libraries(gkplan_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE Boost::headers gkplan_warnings)
set_target_properties(gkplan_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
