# SPDX-License-Identifier: Apache-2.0
# gkplan_bullet: GK-Graph mechanisms simulated in Bullet (btMultiBody), and the
# BULLET backend of SIM. Debian's libbullet-dev ships a double-precision build
# (the *-float64 libraries): the planner's states are doubles, so use it.
find_package(Bullet REQUIRED CONFIGS BulletConfig-float64.cmake)
set(GKPLAN_BULLET_LIBS)
foreach(lib BulletDynamics BulletCollision LinearMath)
  find_library(GKPLAN_BULLET_${lib} NAMES ${lib}-float64
               HINTS ${BULLET_ROOT_DIR}/${BULLET_LIBRARY_DIRS} REQUIRED)
  list(APPEND GKPLAN_BULLET_LIBS ${GKPLAN_BULLET_${lib}})
endforeach()

add_library(gkplan_bullet STATIC mechanism_world.cc)
target_include_directories(gkplan_bullet PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(gkplan_bullet SYSTEM PRIVATE ${BULLET_ROOT_DIR}/${BULLET_INCLUDE_DIR})
target_compile_definitions(gkplan_bullet PRIVATE BT_USE_DOUBLE_PRECISION)
target_link_libraries(gkplan_bullet PUBLIC gkplan_core PRIVATE ${GKPLAN_BULLET_LIBS} gkplan_warnings)
set_target_properties(gkplan_bullet PROPERTIES POSITION_INDEPENDENT_CODE ON)
