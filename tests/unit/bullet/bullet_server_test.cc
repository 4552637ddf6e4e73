// SPDX-License-Identifier: Apache-2.0
// options.sim = BULLET through the real gkplan-server on loopback: the server
// links and registers the backend, so Plan and Simulate run in Bullet.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "tests/integration/server_process.h"

namespace gkplan {
namespace {

TEST(BulletServer, PlansAndSimulatesWithTheBulletBackend) {
  testing::ServerProcess server;
  const auto stub = v1::Planner::NewStub(grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials()));
  Scenario s = MakeScenario("drawer", 0);
  s.problem.options.sim = SimBackend::kBullet;
  s.problem.candidates.resize(2);
  s.problem.belief = {0.5, 0.5};
  s.problem.actions.forces = {Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                              -Eigen::Vector3d::UnitY()};
  s.problem.actions.step = 0.1;
  s.problem.goal.displacement = 0.2;
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(s.problem);
  grpc::ClientContext plan_context;
  v1::PlanResponse response;
  const grpc::Status status = stub->Plan(&plan_context, request, &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  EXPECT_GT(response.policy().nodes(0).force().x(), 0.5);

  v1::SimulateRequest simulate;
  *simulate.mutable_problem() = request.problem();
  simulate.set_action(0);
  grpc::ClientContext simulate_context;
  v1::SimulateResponse moved;
  ASSERT_TRUE(stub->Simulate(&simulate_context, simulate, &moved).ok());
  // v7 slides out about one step (0.1 m), less the friction the hand leaves.
  EXPECT_NEAR(moved.vertices(6).pose().position().x() - s.problem.vertices[6].pose.translation().x(), 0.1, 0.005);
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace gkplan
