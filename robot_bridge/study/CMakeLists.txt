# SPDX-License-Identifier: Apache-2.0
# gkplan_study: the efficiency study (docs/study.md): the strategies as
# executive Planners, whole episodes on the simulated world observed through
# perception, the CSV records, the summary and the figures.
add_library(gkplan_study STATIC strategies.cc study.cc study_render.cc)
target_link_libraries(gkplan_study PUBLIC gkplan_executive_sim gkplan_reach PRIVATE gkplan_warnings)
