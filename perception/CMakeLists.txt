# SPDX-License-Identifier: Apache-2.0
# gkplan_perception: RGB-D frames -> GK-Graph vertices and candidate
# mechanisms (docs/design.md §7, paper §V-A). PCL stays inside pcl_planes.cc and
# pcl_io.cc behind pcl_backend.h so that only two translation units pay for
# its headers.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
if(NOT TARGET apriltag::apriltag)
  find_package(apriltag REQUIRED)
endif()
find_package(PCL REQUIRED COMPONENTS common io sample_consensus segmentation)
find_package(Boost REQUIRED)
find_package(Protobuf REQUIRED)

# The scene JSON's schema (gkplan-perception scene; docs/perception.md).
set(GKPLAN_SCENE_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(GKPLAN_SCENE_GEN ${GKPLAN_SCENE_GEN_DIR}/perception/scene.pb.cc ${GKPLAN_SCENE_GEN_DIR}/perception/scene.pb.h)
file(MAKE_DIRECTORY ${GKPLAN_SCENE_GEN_DIR})
add_custom_command(
  OUTPUT ${GKPLAN_SCENE_GEN}
  COMMAND protobuf::protoc --proto_path=${CMAKE_SOURCE_DIR} --cpp_out=${GKPLAN_SCENE_GEN_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/scene.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scene.proto
  COMMENT "protoc perception/scene.proto")
add_library(gkplan_perception_proto STATIC ${GKPLAN_SCENE_GEN})
target_include_directories(gkplan_perception_proto SYSTEM PUBLIC ${GKPLAN_SCENE_GEN_DIR})
target_link_libraries(gkplan_perception_proto PUBLIC protobuf::libprotobuf)
set_target_properties(gkplan_perception_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(gkplan_perception STATIC
  io.cc markers.cc rectangles.cc candidates.cc pipeline.cc overlay.cc scene_json.cc
  pcl_planes.cc pcl_io.cc)
target_include_directories(gkplan_perception PUBLIC ${CMAKE_SOURCE_DIR})
target_include_directories(gkplan_perception SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_include_directories(gkplan_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${Boost_INCLUDE_DIRS})
target_compile_definitions(gkplan_perception PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(gkplan_perception
  PUBLIC gkplan_core opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE apriltag::apriltag ${PCL_COMMON_LIBRARIES} ${PCL_IO_LIBRARIES}
          ${PCL_SAMPLE_CONSENSUS_LIBRARIES} ${PCL_SEGMENTATION_LIBRARIES}
          gkplan_perception_proto protobuf::libprotobuf gkplan_warnings)
set_target_properties(gkplan_perception PROPERTIES POSITION_INDEPENDENT_CODE ON)
# GCC 12 reports a false -Wmaybe-uninitialized inside Boost Graph's edge
# iterators (boost/graph/detail/adj_list_edge_iterator.hpp) when
# boykov_kolmogorov_max_flow is inlined; SYSTEM does not cover warnings raised
# after inlining into our function.
set_source_files_properties(candidates.cc PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# gkplan_perception_node: the pipeline on DDS camera frames (`gkplan-perception
# node`); the only perception code that links the DDS layer.
find_package(fmt CONFIG REQUIRED)
add_library(gkplan_perception_node STATIC node.cc)
target_link_libraries(gkplan_perception_node
  PUBLIC gkplan_perception gkplan_dds gkplan_dds_image
  PRIVATE gkplan_convert fmt::fmt gkplan_warnings)
set_target_properties(gkplan_perception_node PROPERTIES POSITION_INDEPENDENT_CODE ON)

# `problem` needs core <-> proto conversion for its PlanRequest output.
find_package(CLI11 REQUIRED)
add_executable(gkplan-perception main.cc)
target_link_libraries(gkplan-perception PRIVATE gkplan_perception gkplan_perception_node gkplan_convert
                      CLI11::CLI11 gkplan_warnings)
