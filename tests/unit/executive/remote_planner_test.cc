// SPDX-License-Identifier: Apache-2.0
// The executive planning through the real gkplan-server over loopback gRPC,
// with a dead address listed first (failover) — the loop that runs on the robot.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "core/scenarios/scenarios.h"
#include "robot_bridge/executive/episode_json.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/kinematic_world.h"
#include "robot_bridge/executive/remote_planner.h"
#include "tests/integration/server_process.h"

namespace gkplan::executive {
namespace {

std::string Timeless(EpisodeResult r) {
  for (PlanRecord& p : r.plans) p.planning_ms = 0.0;
  return EpisodeToJson(r);
}

TEST(RemotePlannerTest, AnEpisodeThroughTheServerEndsAsInProcess) {
  const Scenario s = MakeScenario("cabinet", 2);
  KinematicWorld local_world = MakeScenarioWorld(s);
  InProcessPlanner local;
  const EpisodeResult expected = RunEpisode(s.problem, local_world, local);
  ASSERT_TRUE(expected.success) << expected.reason;

  testing::ServerProcess server;
  RemotePlannerOptions options;
  options.client.servers = {"127.0.0.1:" + std::to_string(testing::UnusedPort()), server.address()};
  options.client.timeout = std::chrono::milliseconds(30000);
  options.retry.sleep = [](std::chrono::milliseconds) {};
  const std::unique_ptr<Planner> remote = MakeRemotePlanner(options);
  KinematicWorld world = MakeScenarioWorld(s);
  const EpisodeResult got = RunEpisode(s.problem, world, *remote);
  EXPECT_EQ(Timeless(got), Timeless(expected));
}

TEST(RemotePlannerTest, NoServerStopsTheEpisodeAsUnreachableAfterTheRetries) {
  const Scenario s = MakeScenario("drawer", 1);
  RemotePlannerOptions options;
  options.client.servers = {"127.0.0.1:" + std::to_string(testing::UnusedPort())};
  options.client.max_attempts = 1;
  options.retry.max_retries = 2;
  int waits = 0;
  options.retry.sleep = [&waits](std::chrono::milliseconds) { ++waits; };
  const std::unique_ptr<Planner> remote = MakeRemotePlanner(options);
  KinematicWorld world = MakeScenarioWorld(s);
  const EpisodeResult r = RunEpisode(s.problem, world, *remote);
  EXPECT_EQ(r.stop, StopReason::kPlannerUnavailable);
  EXPECT_THAT(r.reason, ::testing::StartsWith("planning service unreachable: Plan failed: UNAVAILABLE: after 3 attempts"));
  EXPECT_EQ(waits, 2);
  EXPECT_EQ(r.actions, 0);
}

}  // namespace
}  // namespace gkplan::executive
