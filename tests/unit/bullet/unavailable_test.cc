// SPDX-License-Identifier: Apache-2.0
// A binary that links the handlers but not gkplan_bullet: a well-formed
// request for BULLET is UNIMPLEMENTED (not INVALID_ARGUMENT), a malformed one
// stays INVALID_ARGUMENT.
#include <gtest/gtest.h>

#include "core/scenarios/scenarios.h"
#include "core/sim/simulator.h"
#include "proto/convert/convert.h"

namespace gkplan {
namespace {

v1::PlanningProblem BulletDrawer() {
  Scenario s = MakeScenario("drawer", 0);
  s.problem.options.sim = SimBackend::kBullet;
  return convert::ToProto(s.problem);
}

TEST(WithoutBullet, TheBackendIsNotRegistered) { EXPECT_FALSE(HasSimulatorBackend(SimBackend::kBullet)); }

TEST(WithoutBullet, PlanSimulateAndUpdateBeliefAreUnimplemented) {
  v1::PlanRequest plan;
  *plan.mutable_problem() = BulletDrawer();
  v1::PlanResponse plan_response;
  const grpc::Status a = convert::HandlePlan(plan, Termination{}, &plan_response);
  EXPECT_EQ(a.error_code(), grpc::StatusCode::UNIMPLEMENTED) << a.error_message();
  EXPECT_EQ(a.error_message().rfind("problem.options.sim = BULLET: this simulator backend is not available", 0), 0u)
      << a.error_message();

  v1::SimulateRequest simulate;
  *simulate.mutable_problem() = BulletDrawer();
  simulate.set_action(0);
  v1::SimulateResponse simulate_response;
  EXPECT_EQ(convert::HandleSimulate(simulate, &simulate_response).error_code(), grpc::StatusCode::UNIMPLEMENTED);

  v1::UpdateBeliefRequest update;
  *update.mutable_problem() = BulletDrawer();
  update.set_action(0);
  v1::UpdateBeliefResponse update_response;
  EXPECT_EQ(convert::HandleUpdateBelief(update, &update_response).error_code(), grpc::StatusCode::UNIMPLEMENTED);
}

TEST(WithoutBullet, AMalformedBulletRequestIsStillInvalidArgument) {
  v1::PlanRequest plan;
  *plan.mutable_problem() = BulletDrawer();
  plan.mutable_problem()->mutable_goal()->set_vertex("nowhere");
  v1::PlanResponse response;
  const grpc::Status status = convert::HandlePlan(plan, Termination{}, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(), "problem.goal.vertex: unknown vertex 'nowhere' (expected the id of one of the problem's vertices)");
}

TEST(WithoutBullet, KinematicStillPlans) {
  v1::PlanRequest plan;
  *plan.mutable_problem() = BulletDrawer();
  plan.mutable_problem()->mutable_options()->set_sim(v1::KINEMATIC);
  v1::PlanResponse response;
  EXPECT_TRUE(convert::HandlePlan(plan, Termination{}, &response).ok());
}

}  // namespace
}  // namespace gkplan
