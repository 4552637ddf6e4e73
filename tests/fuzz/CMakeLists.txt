# SPDX-License-Identifier: Apache-2.0
# Fuzz targets (docs/reliability.md). Each fuzz_*.cc defines
# LLVMFuzzerTestOneInput. With GKPLAN_FUZZ (preset fuzz, clang) it is linked
# with libFuzzer; otherwise with standalone_main.cc, which replays the seed
# corpus and the regression inputs and then a fixed number of deterministic
# mutations. Either way `ctest -L fuzz` runs every target for a fixed number
# of executions: GKPLAN_FUZZ_RUNS.
# libFuzzer runs 20 000 coverage-guided executions per target; the standalone
# replay (not coverage guided, in every ordinary build) 20 000 mutations (5 000
# until 20 000 found the PCD SIZE overflow, regressions/perception_frame).
if(GKPLAN_FUZZ)
  set(GKPLAN_FUZZ_RUNS 20000 CACHE STRING "Executions of each fuzz target in its ctest")
else()
  set(GKPLAN_FUZZ_RUNS 20000 CACHE STRING "Executions of each fuzz target in its ctest")
endif()
set(GKPLAN_FUZZ_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_custom_target(gkplan_fuzz_targets)

# gkplan_add_fuzz_target(NAME LIBS...): builds fuzz_NAME and its ctest
# fuzz_NAME.short on corpus/NAME (+ regressions/NAME when it exists).
function(gkplan_add_fuzz_target name)
  set(target fuzz_${name})
  if(GKPLAN_FUZZ)
    add_executable(${target} ${target}.cc)
    target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  else()
    add_executable(${target} ${target}.cc standalone_main.cc)
    target_link_libraries(${target} PRIVATE gkplan_warnings)
  endif()
  target_include_directories(${target} PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARGN})
  add_dependencies(gkplan_fuzz_targets ${target})

  set(inputs ${GKPLAN_FUZZ_DIR}/corpus/${name})
  if(EXISTS ${GKPLAN_FUZZ_DIR}/regressions/${name})
    list(APPEND inputs ${GKPLAN_FUZZ_DIR}/regressions/${name})
  endif()
  list(JOIN inputs "' '" inputs)
  set(inputs "'${inputs}'")
  set(work ${CMAKE_CURRENT_BINARY_DIR}/work/${name})
  if(GKPLAN_FUZZ)
    # libFuzzer adds what it finds to the first directory: a scratch one, so the
    # source corpus changes only by hand (docs/reliability.md, "long runs").
    add_test(NAME ${target}.short
      COMMAND sh -c "mkdir -p '${work}/new' && cd '${work}' && exec '$<TARGET_FILE:${target}>' \
-runs=${GKPLAN_FUZZ_RUNS} -seed=1 -timeout=20 -rss_limit_mb=3072 -print_final_stats=1 \
'${work}/new' ${inputs}")
  else()
    add_test(NAME ${target}.short
      COMMAND sh -c "mkdir -p '${work}' && cd '${work}' && exec '$<TARGET_FILE:${target}>' \
-runs=${GKPLAN_FUZZ_RUNS} -seed=1 ${inputs}")
  endif()
  set_tests_properties(${target}.short PROPERTIES LABELS fuzz TIMEOUT 900)
endfunction()

gkplan_add_fuzz_target(plan_request gkplan_server gkplan_convert)
gkplan_add_fuzz_target(update_belief gkplan_server gkplan_convert)
gkplan_add_fuzz_target(simulate gkplan_server gkplan_convert)
gkplan_add_fuzz_target(world gkplan_server gkplan_convert)
if(TARGET gkplan_perception)
  gkplan_add_fuzz_target(perception_frame gkplan_perception)
endif()

# Writes the binary and size-reduced seeds of corpus/ from the recorded
# requests and tests/data (docs/reliability.md); run by hand, its output is
# committed.
if(NOT GKPLAN_FUZZ AND TARGET gkplan_perception)
  add_executable(fuzz_make_seeds make_seeds.cc)
  target_include_directories(fuzz_make_seeds PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(fuzz_make_seeds PRIVATE gkplan_convert gkplan_perception gkplan_warnings)
endif()
if(TARGET gkplan_dds_image)
  gkplan_add_fuzz_target(dds_sample gkplan_dds gkplan_dds_image)
endif()
