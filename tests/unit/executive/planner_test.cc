// SPDX-License-Identifier: Apache-2.0
// The executive's planners: the in-process one and the retries around any.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <vector>

#include "core/scenarios/scenarios.h"
#include "proto/convert/convert.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/kinematic_world.h"
#include "robot_bridge/executive/planner.h"

namespace gkplan::executive {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using std::chrono::milliseconds;

/// The real in-process planner behind a failing front: the first `failures`
/// calls (Plan and UpdateBelief counted together) answer `code` without
/// reaching it, as a server that is down would.
class FlakyPlanner final : public Planner {
 public:
  FlakyPlanner(int failures, grpc::StatusCode code) : failures_(failures), code_(code) {}
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    ++calls_;
    if (failures_ > 0) {
      --failures_;
      return {code_, "planner down"};
    }
    return real_.Plan(request, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    ++calls_;
    if (failures_ > 0) {
      --failures_;
      return {code_, "planner down"};
    }
    return real_.UpdateBelief(request, response);
  }
  int calls() const { return calls_; }

 private:
  int failures_;
  grpc::StatusCode code_;
  int calls_ = 0;
  InProcessPlanner real_;
};

struct Retried {
  std::unique_ptr<RetryingPlanner> planner;
  FlakyPlanner* flaky = nullptr;
  std::vector<milliseconds> waits;
};

std::unique_ptr<Retried> MakeRetried(int failures, grpc::StatusCode code, int max_retries) {
  auto r = std::make_unique<Retried>();
  auto flaky = std::make_unique<FlakyPlanner>(failures, code);
  r->flaky = flaky.get();
  RetryOptions options;
  options.max_retries = max_retries;
  options.initial_backoff = milliseconds(100);
  options.max_backoff = milliseconds(300);
  options.sleep = [w = &r->waits](milliseconds d) { w->push_back(d); };
  r->planner = std::make_unique<RetryingPlanner>(std::move(flaky), options);
  return r;
}

v1::PlanRequest DrawerRequest() {
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(MakeScenario("drawer", 0).problem);
  return request;
}

TEST(RetryingPlannerTest, UnavailableIsRetriedWithDoublingBackoffUntilItAnswers) {
  const auto r = MakeRetried(3, grpc::StatusCode::UNAVAILABLE, 5);
  v1::PlanResponse response;
  const grpc::Status status = r->planner->Plan(DrawerRequest(), &response);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.status(), v1::OPTIMAL);
  EXPECT_EQ(r->flaky->calls(), 4);
  EXPECT_EQ(r->planner->retries(), 3u);
  EXPECT_THAT(r->waits, ElementsAre(milliseconds(100), milliseconds(200), milliseconds(300)));
}

TEST(RetryingPlannerTest, DeadlineExceededIsRetriedToo) {
  const auto r = MakeRetried(1, grpc::StatusCode::DEADLINE_EXCEEDED, 1);
  v1::PlanResponse response;
  EXPECT_TRUE(r->planner->Plan(DrawerRequest(), &response).ok());
  EXPECT_EQ(r->flaky->calls(), 2);
}

TEST(RetryingPlannerTest, GivesUpAfterTheRetriesNamingTheAttempts) {
  const auto r = MakeRetried(10, grpc::StatusCode::UNAVAILABLE, 2);
  v1::PlanResponse response;
  const grpc::Status status = r->planner->Plan(DrawerRequest(), &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(status.error_message(), "after 3 attempts: planner down");
  EXPECT_EQ(r->flaky->calls(), 3);
}

TEST(RetryingPlannerTest, OtherErrorsAreNotRetried) {
  const auto r = MakeRetried(1, grpc::StatusCode::INVALID_ARGUMENT, 5);
  v1::PlanResponse response;
  EXPECT_EQ(r->planner->Plan(DrawerRequest(), &response).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(r->flaky->calls(), 1);
  EXPECT_TRUE(r->waits.empty());
}

TEST(RetryingPlannerTest, BadOptionsAreRejectedNamingTheField) {
  RetryOptions options;
  options.max_retries = -1;
  try {
    RetryingPlanner planner(std::make_unique<InProcessPlanner>(), options);
    ADD_FAILURE() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "max_retries: -1 (expected >= 0)");
  }
  try {
    RetryingPlanner planner(nullptr, {});
    ADD_FAILURE() << "no InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "inner: null (expected a planner to retry)");
  }
}

TEST(RetryingPlannerTest, AnEpisodeRidesOutAnOutageAndEndsAsWithoutOne) {
  const Scenario s = MakeScenario("cabinet", 1);
  KinematicWorld clean_world = MakeScenarioWorld(s);
  InProcessPlanner clean;
  const EpisodeResult expected = RunEpisode(s.problem, clean_world, clean);

  const auto r = MakeRetried(2, grpc::StatusCode::UNAVAILABLE, 3);
  KinematicWorld world = MakeScenarioWorld(s);
  const EpisodeResult got = RunEpisode(s.problem, world, *r->planner);
  EXPECT_TRUE(got.success) << got.reason;
  EXPECT_EQ(got.actions, expected.actions);
  EXPECT_EQ(got.final_belief, expected.final_belief);
  EXPECT_EQ(r->planner->retries(), 2u);
}

TEST(RetryingPlannerTest, AnEpisodeStopsWhenThePlannerStaysUnreachable) {
  const Scenario s = MakeScenario("cabinet", 1);
  const auto r = MakeRetried(1000, grpc::StatusCode::UNAVAILABLE, 3);
  KinematicWorld world = MakeScenarioWorld(s);
  const EpisodeResult got = RunEpisode(s.problem, world, *r->planner);
  EXPECT_FALSE(got.success);
  EXPECT_EQ(got.stop, StopReason::kPlannerUnavailable);
  EXPECT_EQ(got.reason, "planning service unreachable: Plan failed: UNAVAILABLE: after 4 attempts: planner down");
  EXPECT_EQ(got.actions, 0);
}

TEST(InProcessPlannerTest, AnswersLikeTheServerHandlers) {
  InProcessPlanner planner;
  v1::PlanResponse response;
  ASSERT_TRUE(planner.Plan(DrawerRequest(), &response).ok());
  v1::PlanResponse direct;
  ASSERT_TRUE(convert::HandlePlan(DrawerRequest(), Termination(), &direct).ok());
  EXPECT_EQ(response.expected_cost(), direct.expected_cost());
  EXPECT_EQ(response.policy().nodes_size(), direct.policy().nodes_size());
}

TEST(InProcessPlannerTest, AnExpansionCapGivesTheBestPolicySoFar) {
  InProcessPlannerOptions options;
  options.max_expansions = 2;
  InProcessPlanner planner(options);
  v1::PlanRequest request;
  *request.mutable_problem() = convert::ToProto(MakeScenario("cabinet", 0).problem);
  v1::PlanResponse response;
  ASSERT_TRUE(planner.Plan(request, &response).ok());
  EXPECT_EQ(response.status(), v1::BUDGET_EXHAUSTED);
  EXPECT_LE(response.stats().expansions(), 2u);
}

TEST(InProcessPlannerTest, ABadRequestIsInvalidArgumentWithThePath) {
  InProcessPlanner planner;
  v1::PlanRequest request = DrawerRequest();
  request.mutable_problem()->set_belief(0, -1.0);
  v1::PlanResponse response;
  const grpc::Status status = planner.Plan(request, &response);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(status.error_message(), HasSubstr("problem.belief[0]"));
}

/// The real planner whose policies come back with an all-zero quaternion in
/// every predicted vertex pose, as a broken server might send them.
class CorruptingPlanner final : public Planner {
 public:
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    const grpc::Status status = real_.Plan(request, response);
    for (v1::PolicyNode& node : *response->mutable_policy()->mutable_nodes()) {
      // Present but all zero: an error, not identity (gkplan.proto).
      for (v1::Vertex& v : *node.mutable_vertices()) v.mutable_pose()->mutable_orientation()->Clear();
    }
    return status;
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return real_.UpdateBelief(request, response);
  }

 private:
  InProcessPlanner real_;
};

TEST(PlannerFaultTest, AMalformedPolicyStopsTheEpisodeAsAPlannerError) {
  const Scenario s = MakeScenario("cabinet", 1);
  KinematicWorld world = MakeScenarioWorld(s);
  CorruptingPlanner planner;
  const EpisodeResult r = RunEpisode(s.problem, world, planner);
  EXPECT_EQ(r.stop, StopReason::kPlannerError);
  EXPECT_THAT(r.reason, ::testing::StartsWith("planner error: malformed response: "));
  EXPECT_THAT(r.reason, HasSubstr("orientation"));
}

}  // namespace
}  // namespace gkplan::executive
