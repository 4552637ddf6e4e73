// SPDX-License-Identifier: Apache-2.0
// The invariants every policy the planner sends must satisfy, checked on the
// gkplan.v1 messages users receive and files hold (`gkplan check-policy`, the
// unit, integration and replay tests).
#pragma once

#include <string>

#include "core/problem.h"
#include "core/solvers/policy.h"
#include "gkplan/v1/gkplan.pb.h"

namespace gkplan::convert {

/// Checks that `response` is a well-formed answer to `problem` and returns the
/// first violation, naming the node and the quantity (e.g. "node 7: outcome
/// probabilities sum to 0.75, expected 1 within 1e-9"), or an empty string.
///
/// Every policy:
/// - status is OPTIMAL, BUDGET_EXHAUSTED or INFEASIBLE; node k has id k; every
///   node is reachable from node 0 along outcomes; expected_cost is node 0's
///   value (within 1e-9, relative above 1);
/// - every node holds one vertex per request vertex, with the request's ids in
///   order, and a belief of one probability per candidate summing to 1 within
///   1e-9; its candidates are those with non-zero belief;
/// - node 0 holds the request's vertex poses (positions within 1e-9 m,
///   rotation matrices within 1e-9) and its belief (uniform when empty; zero
///   entries dropped and the rest renormalised, as the planner does);
/// - at most one of goal, dead_end, frontier is set; a node with one of them
///   is terminal (action -1, no outcomes), any other node has an action of the
///   action set, that action's force (within 1e-9) and outcomes, so a path
///   stops only at a goal, dead-end or frontier node;
/// - outcomes name existing nodes, their candidate sets partition the node's
///   candidates, each probability is the node's belief mass on its candidates
///   and they sum to 1 within 1e-9; an outcome's node holds the node's belief
///   restricted to the outcome's candidates and renormalised (within 1e-9).
///
/// Converged policies (OPTIMAL and INFEASIBLE) also:
/// - have no frontier node, and from every node a goal or dead-end node is
///   reachable (no cycle of non-terminal nodes closes on itself); OPTIMAL ones
///   hold a goal node, INFEASIBLE ones none;
/// - goal nodes have value 0, dead-end nodes the dead-end cost, and every
///   other node the Bellman value of its action: Σ_o p_o (per_action +
///   per_meter × |Δp| + V_o), with |Δp| [m] the distance the action vertex
///   (actions.vertex, else goal.vertex) moved between the node's state and
///   the outcome's, within epsilon + per_meter × √3 × state_tolerance (a
///   node's state is the first state the planner met in its tolerance cell,
///   and the cost was taken to the state actually reached) + 1e-9 relative.
///
/// BUDGET_EXHAUSTED policies are a search cut short: their values are
/// estimates and their best actions may loop, so neither is checked.
/// @param problem the request's problem; its defaults (costs, epsilon,
///   dead-end cost, tolerance) are the ones the planner applied.
/// @throws InvalidArgument (paths `problem.…`) when `problem` is not a valid
///   problem (FromProto).
std::string CheckPolicy(const v1::PlanningProblem& problem, const v1::PlanResponse& response);

/// CheckPolicy on ToProto(problem) and ToProto(result, "", problem.vertices):
/// the same check for a core solve, as the core tests use it.
std::string CheckPolicy(const Problem& problem, const PlanResult& result);

}  // namespace gkplan::convert
