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

# gkplan_simworld: the transport-free simulated world (Bullet truth + camera)
# that gkplan-simworld wraps.
add_library(gkplan_simworld STATIC simworld/world.cc)
target_link_libraries(gkplan_simworld PUBLIC gkplan_simcamera gkplan_bullet PRIVATE gkplan_warnings)
set_target_properties(gkplan_simworld PROPERTIES POSITION_INDEPENDENT_CODE ON)
