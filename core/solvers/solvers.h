// SPDX-License-Identifier: Apache-2.0
// Solvers for the belief MDP. Each solve owns its workspace (the explicit
// search graph), so solves over one shared BeliefMdp run concurrently.
#pragma once

#include "core/bmdp/belief_mdp.h"
#include "core/solvers/search_graph.h"
#include "core/solvers/policy.h"
#include "core/solvers/termination.h"

namespace gkplan {

/// LAO* (Hansen and Zilberstein, "LAO*: A heuristic search algorithm that
/// finds solutions with loops", AIJ 2001), in its improved form: depth-first
/// traversals of the best partial solution graph expand its tips and back up
/// values in post-order, until a traversal expands nothing and the Bellman
/// residual over the solution graph is below ε (paper Algorithm 1).
PlanResult SolveLaoStar(const BeliefMdp& mdp, const Termination& termination);
/// LAO* on a given workspace: nodes already in `graph` (e.g. from a value
/// iteration run, after ForgetExpansions) keep their representatives, so both
/// solvers face exactly the same belief MDP.
PlanResult SolveLaoStar(SearchGraph& graph, const Termination& termination);

/// Value iteration over the whole reachable belief space: the reference LAO*
/// must match and the baseline it must beat in expansions.
PlanResult SolveValueIteration(const BeliefMdp& mdp, const Termination& termination);
PlanResult SolveValueIteration(SearchGraph& graph, const Termination& termination);

}  // namespace gkplan
