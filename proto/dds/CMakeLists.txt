# SPDX-License-Identifier: Apache-2.0
# gkplan_dds_types: C types and topic descriptors that idlc (cyclonedds-tools)
# generates from the DDS topic types in this directory. Generated code is
# compiled without gkplan_warnings.
find_package(CycloneDDS CONFIG REQUIRED)
find_program(GKPLAN_IDLC idlc REQUIRED)

set(GKPLAN_IDL_NAMES builtin_interfaces std_msgs geometry_msgs sensor_msgs gkplan_msgs)
set(GKPLAN_IDL_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GKPLAN_IDL_GEN_DIR})
set(GKPLAN_IDL_FILES "")
foreach(name IN LISTS GKPLAN_IDL_NAMES)
  list(APPEND GKPLAN_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
endforeach()
set(GKPLAN_IDL_SRCS "")
foreach(name IN LISTS GKPLAN_IDL_NAMES)
  set(outputs ${GKPLAN_IDL_GEN_DIR}/${name}.c ${GKPLAN_IDL_GEN_DIR}/${name}.h)
  # Any .idl may include the others, so each output depends on all of them.
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${GKPLAN_IDLC} -x final -I ${CMAKE_CURRENT_SOURCE_DIR} -o ${GKPLAN_IDL_GEN_DIR}
            ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl
    DEPENDS ${GKPLAN_IDL_FILES}
    COMMENT "idlc proto/dds/${name}.idl"
    VERBATIM)
  list(APPEND GKPLAN_IDL_SRCS ${outputs})
endforeach()

add_library(gkplan_dds_types STATIC ${GKPLAN_IDL_SRCS})
target_include_directories(gkplan_dds_types SYSTEM PUBLIC ${GKPLAN_IDL_GEN_DIR})
target_link_libraries(gkplan_dds_types PUBLIC CycloneDDS::ddsc)
set_target_properties(gkplan_dds_types PROPERTIES POSITION_INDEPENDENT_CODE ON)
