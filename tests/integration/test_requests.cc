// SPDX-License-Identifier: Apache-2.0
#include "tests/integration/test_requests.h"

#include <stdexcept>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"

namespace gkplan::testing {
namespace {

v1::PlanningProblem ScenarioProblem(const std::string& name) {
  return convert::ToProto(MakeScenario(name, 0).problem);
}

}  // namespace

v1::PlanRequest SmallPlan(const std::string& name, v1::Solver solver,
                          std::uint32_t sphere_samples, double displacement) {
  v1::PlanRequest request;
  *request.mutable_problem() = ScenarioProblem(name);
  request.set_request_id(name + "-small");
  request.mutable_problem()->mutable_goal()->set_displacement(displacement);
  request.mutable_problem()->mutable_actions()->set_sphere_samples(sphere_samples);
  request.mutable_problem()->mutable_options()->set_solver(solver);
  return request;
}

v1::PlanRequest HardPlan() {
  v1::PlanRequest request;
  *request.mutable_problem() = ScenarioProblem("latched-door");
  request.set_request_id("hard");
  auto& problem = *request.mutable_problem();
  problem.mutable_goal()->set_displacement(1.0);
  problem.mutable_actions()->set_sphere_samples(64);
  problem.mutable_actions()->set_step(0.01);
  return request;
}

v1::PlanRequest CappedPlan(std::uint64_t max_expansions) {
  v1::PlanRequest request = HardPlan();
  request.set_request_id("capped");
  request.mutable_problem()->mutable_options()->set_max_expansions(max_expansions);
  return request;
}

v1::SimulateRequest SimulateOn(const std::string& name, std::uint32_t candidate,
                               std::uint32_t action) {
  v1::SimulateRequest request;
  *request.mutable_problem() = ScenarioProblem(name);
  request.set_candidate(candidate);
  request.set_action(action);
  return request;
}

v1::UpdateBeliefRequest UpdateBeliefOn(const std::string& name, std::uint32_t truth,
                                       std::uint32_t action) {
  const v1::SimulateRequest simulate = SimulateOn(name, truth, action);
  v1::SimulateResponse after;
  const grpc::Status status = convert::HandleSimulate(simulate, &after);
  if (!status.ok()) throw std::runtime_error("simulate: " + status.error_message());
  v1::UpdateBeliefRequest request;
  *request.mutable_problem() = simulate.problem();
  request.set_action(action);
  *request.mutable_observed() = after.vertices();
  return request;
}

void ClearTiming(google::protobuf::Message* response) {
  if (auto* plan = dynamic_cast<v1::PlanResponse*>(response)) {
    plan->mutable_stats()->clear_planning_ms();
  }
}

void AnswerInProcess(Exchange& exchange) {
  if (const auto* plan = dynamic_cast<const v1::PlanRequest*>(exchange.request.get())) {
    auto response = std::make_unique<v1::PlanResponse>();
    exchange.status = convert::HandlePlan(*plan, Termination(), response.get());
    exchange.response = std::move(response);
  } else if (const auto* update =
                 dynamic_cast<const v1::UpdateBeliefRequest*>(exchange.request.get())) {
    auto response = std::make_unique<v1::UpdateBeliefResponse>();
    exchange.status = convert::HandleUpdateBelief(*update, response.get());
    exchange.response = std::move(response);
  } else if (const auto* simulate =
                 dynamic_cast<const v1::SimulateRequest*>(exchange.request.get())) {
    auto response = std::make_unique<v1::SimulateResponse>();
    exchange.status = convert::HandleSimulate(*simulate, response.get());
    exchange.response = std::move(response);
  } else {
    throw std::logic_error("AnswerInProcess: not a gkplan.v1 request");
  }
  ClearTiming(exchange.response.get());
}

}  // namespace gkplan::testing
