// SPDX-License-Identifier: Apache-2.0
// The result of a solve: the core-side twin of gkplan.v1.PlanResponse.
#pragma once

#include <cstdint>
#include <vector>

#include "core/gkgraph/types.h"

namespace gkplan {

enum class PlanStatus {
  kOptimal,          ///< converged within epsilon
  kBudgetExhausted,  ///< expansion cap or deadline: best policy so far
  kInfeasible,       ///< no policy reaches the goal under any candidate
  kCancelled,        ///< the cancel flag was set: best policy so far
};

const char* ToString(PlanStatus status);

struct Outcome {
  std::uint32_t node = 0;  ///< successor node id
  double probability = 0.0;
  std::vector<std::uint32_t> candidates;  ///< indices of the candidates leading there
};

struct PolicyNode {
  std::uint32_t id = 0;  ///< 0 = start
  State vertices;        ///< the predicted state
  std::vector<double> belief;  ///< one per candidate
  bool goal = false;
  bool dead_end = false;
  bool frontier = false;  ///< not expanded (only when the budget ran out)
  double value = 0.0;     ///< expected cost to go
  int action = -1;        ///< index into the action set; -1 at terminal nodes
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  std::vector<Outcome> outcomes;
};

struct Policy {
  std::vector<PolicyNode> nodes;
};

struct PlanStats {
  std::uint64_t expansions = 0;  ///< belief states expanded
  std::uint64_t sim_calls = 0;
  std::uint64_t backups = 0;
  std::uint32_t iterations = 0;
  std::uint64_t states_generated = 0;
  std::uint32_t solution_size = 0;  ///< nodes reachable under the policy
  double planning_ms = 0.0;
};

struct PlanResult {
  PlanStatus status = PlanStatus::kOptimal;
  double expected_cost = 0.0;
  Policy policy;
  PlanStats stats;
};

}  // namespace gkplan
