# SPDX-License-Identifier: Apache-2.0
# gkplan_client: planner backends (in-process or remote) and the CLI commands.
# gkplan: the command-line tool (main.cc only registers the commands).
find_package(CLI11 CONFIG REQUIRED)

set(GKPLAN_CLIENT_SRCS
  backend.cc
  check_commands.cc
  cli.cc
  plan_commands.cc
  policy_view.cc
  render.cc
  render_commands.cc
  scenario_commands.cc
  show_commands.cc
  remote.cc
  record_replay.cc
  bench_server.cc
  fit_commands.cc)

add_library(gkplan_client STATIC ${GKPLAN_CLIENT_SRCS})
target_include_directories(gkplan_client PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(gkplan_client
  PUBLIC gkplan_convert gkplan_proto CLI11::CLI11
  PRIVATE gkplan_warnings)
# FindRepoFile (cli.cc) looks in the source tree too.
set_source_files_properties(cli.cc PROPERTIES COMPILE_DEFINITIONS GKPLAN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

add_executable(gkplan main.cc)
target_link_libraries(gkplan PRIVATE gkplan_client gkplan_bullet gkplan_warnings)

# `gkplan topics`: the one command that speaks DDS, in a library of its own so
# that gkplan_client does not depend on Cyclone DDS.
add_library(gkplan_client_topics STATIC topics_commands.cc)
target_link_libraries(gkplan_client_topics PUBLIC gkplan_client PRIVATE gkplan_dds gkplan_warnings)
target_link_libraries(gkplan PRIVATE gkplan_client_topics)

# `gkplan episode`: starts the whole system (server, simworld, perception,
# bridge) and reads the DDS status; in a library of its own, as topics.
add_library(gkplan_client_episode STATIC episode_commands.cc)
target_link_libraries(gkplan_client_episode PUBLIC gkplan_client PRIVATE gkplan_dds gkplan_executive gkplan_warnings)
target_link_libraries(gkplan PRIVATE gkplan_client_episode)

# `gkplan study`: the efficiency study (robot_bridge/study, docs/study.md);
# it needs the simulated world and perception.
if(GKPLAN_BUILD_PERCEPTION)
  add_library(gkplan_client_study STATIC study_commands.cc)
  target_link_libraries(gkplan_client_study PUBLIC gkplan_client
                        PRIVATE gkplan_study gkplan_executive_remote gkplan_warnings)
  target_link_libraries(gkplan PRIVATE gkplan_client_study)
  target_compile_definitions(gkplan PRIVATE GKPLAN_HAVE_STUDY)
endif()
