# SPDX-License-Identifier: Apache-2.0
# gkplan_dds: the one Cyclone DDS layer (participant, topics, readers,
# writers, candidate-set packing). gkplan_dds_image: camera messages to and
# from OpenCV, kept apart so that gkplan_dds needs no OpenCV.
find_package(spdlog CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)

add_library(gkplan_dds STATIC participant.cc topics.cc messages.cc candidates.cc)
target_include_directories(gkplan_dds PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_dds
  PUBLIC gkplan_core gkplan_proto Eigen3::Eigen
  PRIVATE gkplan_dds_types gkplan_convert spdlog::spdlog fmt::fmt gkplan_warnings)
set_target_properties(gkplan_dds PROPERTIES POSITION_INDEPENDENT_CODE ON)

find_package(OpenCV REQUIRED COMPONENTS core imgproc)
add_library(gkplan_dds_image STATIC image.cc)
target_include_directories(gkplan_dds_image SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(gkplan_dds_image
  PUBLIC gkplan_dds opencv_core opencv_imgproc
  PRIVATE fmt::fmt gkplan_warnings)
set_target_properties(gkplan_dds_image PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The configuration files of deploy/cyclonedds, for tests and the demo.
set(GKPLAN_DDS_LOOPBACK_CONFIG "${CMAKE_SOURCE_DIR}/deploy/cyclonedds/loopback.xml" CACHE INTERNAL "")
