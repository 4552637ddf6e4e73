# SPDX-License-Identifier: Apache-2.0
# dds/: gkplan_dds, the one Cyclone DDS layer.
add_subdirectory(dds)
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

# gkplan_reach: arm reachability from a URDF (urdfdom), its KDL chain
# (kdl_parser) and KDL's inverse kinematics. kdl_parser's own CMake config
# pulls in ROS's urdf/pluginlib/ament packages, so it is found by its library
# and header instead.
# gkplan_reachability: the one Reachability interface (reach/reachability.h)
# and the models without an arm (everything, a sphere, an offset): light, so
# the executive links it without KDL.
add_library(gkplan_reachability STATIC reach/reachability.cc)
target_include_directories(gkplan_reachability PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_reachability PUBLIC gkplan_core Eigen3::Eigen PRIVATE gkplan_warnings)
set_target_properties(gkplan_reachability PROPERTIES POSITION_INDEPENDENT_CODE ON)

find_package(urdfdom REQUIRED)
find_package(orocos_kdl REQUIRED)
find_library(GKPLAN_KDL_PARSER_LIBRARY kdl_parser REQUIRED)
find_path(GKPLAN_KDL_PARSER_INCLUDE_DIR kdl_parser/kdl_parser.hpp REQUIRED)
add_library(gkplan_reach STATIC reach/arm_model.cc reach/arm_reachability.cc reach/pr2.cc)
target_include_directories(gkplan_reach PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(gkplan_reach SYSTEM PRIVATE ${GKPLAN_KDL_PARSER_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS}
                           ${urdfdom_INCLUDE_DIRS})
target_link_libraries(gkplan_reach PUBLIC gkplan_reachability gkplan_core Eigen3::Eigen
                      PRIVATE ${GKPLAN_KDL_PARSER_LIBRARY} ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
                      gkplan_warnings)
set_target_properties(gkplan_reach PROPERTIES POSITION_INDEPENDENT_CODE ON)

# gkplan_simworld: the transport-free simulated world (Bullet truth + camera)
# that gkplan-simworld wraps.
add_library(gkplan_simworld STATIC simworld/world.cc)
target_link_libraries(gkplan_simworld PUBLIC gkplan_simcamera gkplan_bullet PRIVATE gkplan_warnings)
set_target_properties(gkplan_simworld PROPERTIES POSITION_INDEPENDENT_CODE ON)

# gkplan_executive: Algorithm 3 (sense-plan-act) with the World, Planner and
# Reachability (reach/reachability.h) interfaces, the in-process kinematic world and planner, and the
# episode record (episode.json, belief and path pictures). No transport.
add_library(gkplan_executive STATIC
  executive/executive.cc
  executive/planner.cc
  executive/kinematic_world.cc
  executive/episode_json.cc
  executive/render.cc
  executive/true_candidate.cc)
target_include_directories(gkplan_executive PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_executive PUBLIC gkplan_core gkplan_convert gkplan_proto gkplan_reachability
                      PRIVATE gkplan_warnings)
set_target_properties(gkplan_executive PROPERTIES POSITION_INDEPENDENT_CODE ON)

# gkplan_executive_remote: the planning service over gRPC (client/remote.h)
# behind the executive's Planner interface, with retries.
add_library(gkplan_executive_remote STATIC executive/remote_planner.cc)
target_link_libraries(gkplan_executive_remote PUBLIC gkplan_executive gkplan_client PRIVATE gkplan_warnings)

# gkplan_executive_sim: the executive's World over the simulated world
# (Bullet truth + synthetic camera) observed through the real perception, and
# the problem perceived from its first frame. Apart from gkplan_executive so
# that the executive stays free of perception, PCL and Bullet.
if(TARGET gkplan_perception)
  add_library(gkplan_executive_sim STATIC executive/sim_world.cc)
  target_link_libraries(gkplan_executive_sim PUBLIC gkplan_executive gkplan_simworld gkplan_perception gkplan_reach
                        PRIVATE gkplan_warnings)
  set_target_properties(gkplan_executive_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()

# gkplan_simnode + gkplan-simworld: SimWorld on DDS (docs/simworld.md).
find_package(spdlog CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
add_library(gkplan_simnode STATIC simworld/node.cc)
target_link_libraries(gkplan_simnode PUBLIC gkplan_simworld gkplan_dds gkplan_dds_image gkplan_convert
                      PRIVATE spdlog::spdlog fmt::fmt gkplan_warnings)
add_executable(gkplan-simworld simworld/main.cc)
target_link_libraries(gkplan-simworld PRIVATE gkplan_simnode CLI11::CLI11 spdlog::spdlog fmt::fmt gkplan_warnings)

# gkplan-bridge: the executive over DDS (DdsWorld) with the remote planner and
# the arm's reachability (docs/episode.md).
find_package(fmt CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
if(TARGET gkplan_client)
  add_library(gkplan_bridge STATIC bridge/dds_world.cc bridge/bridge.cc)
  target_link_libraries(gkplan_bridge PUBLIC gkplan_executive_remote gkplan_dds gkplan_reach
                        PRIVATE fmt::fmt gkplan_warnings)
  add_executable(gkplan-bridge bridge/main.cc)
  target_link_libraries(gkplan-bridge PRIVATE gkplan_bridge CLI11::CLI11 gkplan_warnings)
endif()

# gkplan_study: the efficiency study (robot_bridge/study, docs/study.md).
if(TARGET gkplan_executive_sim)
  add_subdirectory(study)
endif()
