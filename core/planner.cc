// SPDX-License-Identifier: Apache-2.0
#include "core/planner.h"

#include <algorithm>
#include <chrono>

#include "core/bmdp/belief_mdp.h"
#include "core/solvers/solvers.h"
#include "core/util/format.h"

namespace gkplan {

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kOptimal: return "OPTIMAL";
    case PlanStatus::kBudgetExhausted: return "BUDGET_EXHAUSTED";
    case PlanStatus::kInfeasible: return "INFEASIBLE";
    case PlanStatus::kCancelled: return "CANCELLED";
  }
  return "UNKNOWN";
}

void ValidateProblem(const Problem& problem) { BeliefMdp mdp(problem); }

PlanResult Plan(const Problem& problem, const Termination& termination) {
  const auto t0 = std::chrono::steady_clock::now();
  const BeliefMdp mdp(problem);
  Termination bounded = termination;
  const std::uint64_t own_cap =
      problem.options.max_expansions == 0 ? kDefaultMaxExpansions : problem.options.max_expansions;
  bounded.WithMaxExpansions(std::min(own_cap, termination.max_expansions()));
  PlanResult result = problem.options.solver == SolverKind::kValueIteration ? SolveValueIteration(mdp, bounded)
                                                                             : SolveLaoStar(mdp, bounded);
  result.stats.planning_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

Eigen::Vector3d ActionForce(const Problem& problem, std::uint32_t index) {
  const std::vector<Eigen::Vector3d> forces = ResolveForces(problem.actions);
  if (index >= forces.size()) {
    throw InvalidArgument(Format("action: {} (expected an index below {}, the size of the action set)", index,
                                 forces.size()));
  }
  return forces[index];
}

State Simulate(const Problem& problem, std::uint32_t candidate, const Eigen::Vector3d& force) {
  const BeliefMdp mdp(problem);
  if (candidate >= mdp.num_candidates()) {
    throw InvalidArgument(Format("candidate: {} (expected an index below {}, the number of candidates)", candidate,
                                 mdp.num_candidates()));
  }
  CheckActionForce(force, problem.actions.step, "force");
  return mdp.simulator().Step(mdp.graphs()[candidate], mdp.start(), mdp.action_vertex(), force);
}

}  // namespace gkplan
