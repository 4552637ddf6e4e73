# SPDX-License-Identifier: Apache-2.0
# Google Benchmark executables. Each entry is "<name>|<lib>,<lib>...": the
# bench <name>.cc is built only when it exists and every library it needs is
# a target, so an entry never breaks a build that leaves its part out.
# Add yours as a new entry.
find_package(benchmark REQUIRED)

set(GKPLAN_BENCHMARKS
  "perception_bench|gkplan_perception,gkplan_simcamera"
  "core_bench|gkplan_core,gkplan_convert"
  "bullet_bench|gkplan_bullet"
  "service_bench|gkplan_convert"
)

foreach(entry IN LISTS GKPLAN_BENCHMARKS)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 libs)
  string(REPLACE "," ";" libs "${libs}")
  set(have_all TRUE)
  foreach(lib IN LISTS libs)
    if(NOT TARGET ${lib})
      set(have_all FALSE)
    endif()
  endforeach()
  if(have_all AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cc)
    add_executable(${name} ${name}.cc)
    target_link_libraries(${name} PRIVATE ${libs} benchmark::benchmark gkplan_warnings)
    target_compile_definitions(${name} PRIVATE GKPLAN_TEST_DATA="${GKPLAN_TEST_DATA}" GKPLAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endif()
endforeach()
