// SPDX-License-Identifier: Apache-2.0
// Requests built from the bundled scenarios, sized for a loaded 2-core
// machine, and their answers computed in-process with the same handlers.
#pragma once

#include <grpcpp/support/status.h>

#include <memory>
#include <string>

#include "gkplan/v1/gkplan.pb.h"

namespace gkplan::testing {

/// Scenario `name` (seed 0) with a short goal and few actions: plans in
/// milliseconds. `displacement` [m].
v1::PlanRequest SmallPlan(const std::string& name, v1::Solver solver = v1::LAO_STAR,
                          std::uint32_t sphere_samples = 8, double displacement = 0.1);

/// A problem whose search needs minutes: the latched door with many actions,
/// a small step and a long goal.
v1::PlanRequest HardPlan();

/// HardPlan capped at `max_expansions`: a search that ends BUDGET_EXHAUSTED,
/// deterministically.
v1::PlanRequest CappedPlan(std::uint64_t max_expansions);

v1::SimulateRequest SimulateOn(const std::string& name, std::uint32_t candidate,
                               std::uint32_t action);

/// After action `action`, the vertices as candidate `truth` predicts them.
v1::UpdateBeliefRequest UpdateBeliefOn(const std::string& name, std::uint32_t truth,
                                       std::uint32_t action);

/// One request of any rpc with the answer the in-process handlers give.
struct Exchange {
  std::string label;
  std::unique_ptr<google::protobuf::Message> request;
  grpc::Status status;
  std::unique_ptr<google::protobuf::Message> response;  ///< planning_ms cleared
};

/// Computes `exchange.status` and `exchange.response` in-process.
void AnswerInProcess(Exchange& exchange);

/// Clears PlanStats.planning_ms (the one field that varies run to run).
void ClearTiming(google::protobuf::Message* response);

}  // namespace gkplan::testing
