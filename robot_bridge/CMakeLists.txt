# SPDX-License-Identifier: Apache-2.0
# gkplan_simcamera: the synthetic RGB-D camera of gkplan-simworld.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
if(NOT TARGET apriltag::apriltag)
  find_package(apriltag REQUIRED)
endif()
add_library(gkplan_simcamera STATIC simworld/camera.cc)
target_include_directories(gkplan_simcamera PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(gkplan_simcamera SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(gkplan_simcamera PUBLIC gkplan_core opencv_core opencv_imgproc
                      PRIVATE apriltag::apriltag gkplan_warnings)
set_target_properties(gkplan_simcamera PROPERTIES POSITION_INDEPENDENT_CODE ON)

# gkplan_executive: Algorithm 3 (sense-plan-act) with the World, Planner and
# Reachability interfaces, the in-process kinematic world and planner, and the
# episode record (episode.json, belief and path pictures). No transport.
add_library(gkplan_executive STATIC
  executive/executive.cc
  executive/planner.cc
  executive/reachability.cc
  executive/kinematic_world.cc
  executive/episode_json.cc
  executive/render.cc)
target_include_directories(gkplan_executive PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_executive PUBLIC gkplan_core gkplan_convert gkplan_proto PRIVATE gkplan_warnings)
set_target_properties(gkplan_executive PROPERTIES POSITION_INDEPENDENT_CODE ON)

# gkplan_executive_remote: the planning service over gRPC (client/remote.h)
# behind the executive's Planner interface, with retries.
add_library(gkplan_executive_remote STATIC executive/remote_planner.cc)
target_link_libraries(gkplan_executive_remote PUBLIC gkplan_executive gkplan_client PRIVATE gkplan_warnings)
