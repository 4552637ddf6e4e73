// SPDX-License-Identifier: Apache-2.0
// The study's strategies (robot_bridge/study/strategies.h) as planners over
// the bundled scenarios' own candidate sets, with the real in-process planner.
#include "robot_bridge/study/strategies.h"

#include <time.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "core/scenarios/scenarios.h"
#include "core/util/format.h"
#include "proto/convert/convert.h"
#include "tests/unit/error_of.h"

namespace gkplan::study {
namespace {

using ::gkplan::testing::ErrorOf;
using ::testing::HasSubstr;

constexpr std::uint64_t kMaxExpansions = 20000;  // per plan: deterministic, no clock

/// The real in-process planner, remembering the last request it was asked to plan.
class Recording final : public executive::Planner {
 public:
  grpc::Status Plan(const v1::PlanRequest& request, v1::PlanResponse* response) override {
    last = request;
    ++plans;
    return inner.Plan(request, response);
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest& request, v1::UpdateBeliefResponse* response) override {
    return inner.UpdateBelief(request, response);
  }
  executive::InProcessPlanner inner;
  v1::PlanRequest last;
  int plans = 0;
};

v1::PlanRequest RequestOf(const Problem& p) {
  v1::PlanRequest r;
  *r.mutable_problem() = convert::ToProto(p);
  r.set_request_id("test");
  return r;
}

StrategyOptions Options() {
  StrategyOptions o;
  o.max_expansions = kMaxExpansions;
  return o;
}

TEST(StrategiesTest, EveryStrategyNameParsesBackToItself) {
  for (Strategy s : AllStrategies()) EXPECT_EQ(ParseStrategy(ToString(s), "--strategies"), s);
  EXPECT_EQ(AllStrategies().size(), 5u);
}

TEST(StrategiesTest, AnUnknownStrategyIsRejectedWithTheKnownNames) {
  const std::string error = ErrorOf([&] { ParseStrategy("greedy", "--strategies"); });
  EXPECT_THAT(error, HasSubstr("--strategies: unknown strategy 'greedy'"));
  EXPECT_THAT(error, HasSubstr("gkplan, value-iteration, most-likely, identify-first, oracle"));
}

TEST(StrategiesTest, TheOracleNeedsTheTrueCandidatesIndex) {
  Recording inner;
  EXPECT_THAT(ErrorOf([&] { MakeStrategyPlanner(Strategy::kOracle, inner, Options()); }),
              HasSubstr("oracle_candidate: -1"));
}

TEST(StrategiesTest, AnIdentifyThresholdOutsideZeroToOneIsRejected) {
  Recording inner;
  StrategyOptions o = Options();
  o.identify_threshold = 1.5;
  EXPECT_THAT(ErrorOf([&] { MakeStrategyPlanner(Strategy::kIdentifyFirst, inner, o); }),
              HasSubstr("identify_threshold: 1.5"));
}

/// A planner that waits `sleep` and then spins until its thread has used
/// `spin_ms` of CPU, reporting `reported_ms` as its planning time.
class Waiting final : public executive::Planner {
 public:
  Waiting(std::chrono::milliseconds sleep, double spin_ms) : sleep_(sleep), spin_ms_(spin_ms) {}
  grpc::Status Plan(const v1::PlanRequest&, v1::PlanResponse* response) override {
    std::this_thread::sleep_for(sleep_);
    const double start = ThreadCpuMs();
    while (ThreadCpuMs() - start < spin_ms_) {
    }
    response->mutable_stats()->set_planning_ms(1e6);
    return grpc::Status::OK;
  }
  grpc::Status UpdateBelief(const v1::UpdateBeliefRequest&, v1::UpdateBeliefResponse*) override {
    return grpc::Status::OK;
  }

 private:
  std::chrono::milliseconds sleep_;
  double spin_ms_;
};

TEST(StrategiesTest, APlanIsTimedInItsThreadsCpuTimeNotTheWallClock) {
  constexpr std::chrono::milliseconds kSleep{300};  // waiting: no CPU
  constexpr double kSpinMs = 40.0;                  // [ms] of CPU the plan uses
  Waiting waiting(kSleep, kSpinMs);
  const auto timed = MakeThreadCpuTimedPlanner(waiting);
  v1::PlanResponse r;
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(timed->Plan(v1::PlanRequest(), &r).ok());
  const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(r.stats().planning_ms(), kSpinMs);
  EXPECT_LT(r.stats().planning_ms(), wall_ms - 250.0) << "the sleep was counted";
  EXPECT_LT(r.stats().planning_ms(), 1e5) << "the inner planner's own figure was kept";
}

double ProcessCpuMs() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// What makes the thread's CPU time the whole planning time: the in-process
// planner starts no threads of its own, so the process uses (nearly) no
// CPU beyond the planning thread's while it plans. A value-iteration plan
// of the cabinet (thousands of expansions) gives the check some weight.
TEST(StrategiesTest, TheInProcessPlannerDoesAllItsWorkInTheCallingThread) {
  Scenario s = MakeScenario("cabinet", 3);
  s.problem.options.solver = SolverKind::kValueIteration;
  s.problem.options.max_expansions = 200000;
  executive::InProcessPlanner in_process;
  const auto timed = MakeThreadCpuTimedPlanner(in_process);
  v1::PlanResponse r;
  const double process_start = ProcessCpuMs();
  ASSERT_TRUE(timed->Plan(RequestOf(s.problem), &r).ok());
  const double process_ms = ProcessCpuMs() - process_start;
  ASSERT_EQ(r.status(), v1::OPTIMAL);
  EXPECT_GT(r.stats().expansions(), 1000u);
  EXPECT_GT(r.stats().planning_ms(), 0.0);
  EXPECT_LE(process_ms, 1.1 * r.stats().planning_ms() + 5.0)
      << "other threads used CPU while planning: thread " << r.stats().planning_ms() << " ms, process " << process_ms
      << " ms";
}

// Value iteration is the reference LAO* must match: the same expected cost on
// the same belief MDP, with at least as many expansions (LAO* prunes).
TEST(StrategiesTest, ValueIterationFindsLaoStarsExpectedCostWithMoreExpansions) {
  const Scenario s = MakeScenario("cabinet", 3);
  Recording inner;
  StrategyOptions o = Options();
  o.max_expansions = 200000;
  v1::PlanResponse lao, vi;
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kGkplan, inner, o)->Plan(RequestOf(s.problem), &lao).ok());
  EXPECT_EQ(inner.last.problem().options().solver(), v1::LAO_STAR);
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kValueIteration, inner, o)->Plan(RequestOf(s.problem), &vi).ok());
  EXPECT_EQ(inner.last.problem().options().solver(), v1::VALUE_ITERATION);
  EXPECT_EQ(inner.last.problem().options().max_expansions(), 200000u);
  ASSERT_EQ(lao.status(), v1::OPTIMAL);
  ASSERT_EQ(vi.status(), v1::OPTIMAL);
  EXPECT_NEAR(lao.expected_cost(), vi.expected_cost(), 1e-4);
  EXPECT_GT(vi.stats().expansions(), lao.stats().expansions());
}

TEST(StrategiesTest, MostLikelyPlansWithAllBeliefOnTheMostLikelyCandidate) {
  Scenario s = MakeScenario("cabinet", 3);
  s.problem.belief = {0.1, 0.2, 0.4, 0.2, 0.1};
  Recording inner;
  v1::PlanResponse r;
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kMostLikely, inner, Options())->Plan(RequestOf(s.problem), &r).ok());
  ASSERT_EQ(inner.last.problem().belief_size(), 5);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(inner.last.problem().belief(i), i == 2 ? 1.0 : 0.0) << i;
  // Every outcome of the policy is candidate 2's alone.
  for (const v1::PolicyNode& n : r.policy().nodes()) {
    for (const v1::Outcome& o : n.outcomes()) EXPECT_THAT(o.candidates(), ::testing::ElementsAre(2u));
  }
}

// With the uniform prior the most likely candidate is a tie broken by index;
// when the goal cannot be reached under it, the next one is planned for.
TEST(StrategiesTest, MostLikelyPlansForTheNextCandidateWhenTheGoalIsOutOfReachUnderTheFirst) {
  const Scenario s = MakeScenario("cabinet", 1);
  Recording inner;
  // Some candidate (the hinge along the handle's side) cannot open the door.
  int stuck = -1;
  for (int k = 0; k < 5 && stuck < 0; ++k) {
    StrategyOptions o = Options();
    o.oracle_candidate = k;
    v1::PlanResponse r;
    ASSERT_TRUE(MakeStrategyPlanner(Strategy::kOracle, inner, o)->Plan(RequestOf(s.problem), &r).ok());
    if (r.status() == v1::INFEASIBLE) stuck = k;
  }
  ASSERT_GE(stuck, 0) << "no candidate of the cabinet is a dead end";
  Problem p = s.problem;
  p.belief.assign(5, 0.1);
  p.belief[stuck] = 0.6;
  v1::PlanResponse r;
  inner.plans = 0;
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kMostLikely, inner, Options())->Plan(RequestOf(p), &r).ok());
  EXPECT_EQ(inner.plans, 2);
  EXPECT_NE(r.status(), v1::INFEASIBLE);
  EXPECT_EQ(inner.last.problem().belief(stuck), 0.0);
}

TEST(StrategiesTest, TheOraclePlansForTheCandidateItWasTold) {
  const Scenario s = MakeScenario("drawer", 2);
  Recording inner;
  StrategyOptions o = Options();
  o.oracle_candidate = static_cast<int>(s.truth);
  v1::PlanResponse oracle, gk;
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kOracle, inner, o)->Plan(RequestOf(s.problem), &oracle).ok());
  EXPECT_EQ(inner.last.problem().belief(static_cast<int>(s.truth)), 1.0);
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kGkplan, inner, o)->Plan(RequestOf(s.problem), &gk).ok());
  // Knowing the truth never costs more than not knowing it.
  EXPECT_LE(oracle.expected_cost(), gk.expected_cost() + 1e-9);
}

TEST(StrategiesTest, ExpectedEntropiesLieBetweenZeroAndTheCurrentEntropy) {
  const Scenario s = MakeScenario("cabinet", 1);
  const EntropyTable t = CalcExpectedEntropies(s.problem, 0.01, 0.05);
  const double h = Entropy(s.problem.belief);
  EXPECT_NEAR(h, std::log(5.0), 1e-12);
  ASSERT_EQ(t.actions.size(), 20u);
  double best = h;
  for (const ActionEntropy& a : t.actions) {
    EXPECT_GE(a.expected_entropy, -1e-12);
    EXPECT_LE(a.expected_entropy, h + 1e-9);
    double p = 0.0;
    for (double q : a.probability) p += q;
    EXPECT_NEAR(p, 1.0, 1e-9);
    best = std::min(best, a.expected_entropy);
  }
  // Some push tells the five axes of the door apart.
  EXPECT_LT(best, 0.5 * h);
  EXPECT_GE(t.sim_calls, 20u * 5u);
}

TEST(StrategiesTest, ACertainBeliefHasNothingLeftToLearn) {
  Scenario s = MakeScenario("cabinet", 1);
  s.problem.belief = {0.0, 1.0, 0.0, 0.0, 0.0};
  for (const ActionEntropy& a : CalcExpectedEntropies(s.problem, 0.01, 0.05).actions) {
    EXPECT_EQ(a.expected_entropy, 0.0);
    EXPECT_EQ(a.outcomes.size(), 1u);
  }
}

TEST(StrategiesTest, IdentifyFirstTakesTheMostInformativePushAndThenReplans) {
  const Scenario s = MakeScenario("cabinet", 1);
  Recording inner;
  v1::PlanResponse r;
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kIdentifyFirst, inner, Options())->Plan(RequestOf(s.problem), &r).ok());
  EXPECT_EQ(inner.plans, 0) << "no LAO* plan before a candidate reaches 0.95";
  const EntropyTable t = CalcExpectedEntropies(s.problem, 0.01, 0.05);
  ASSERT_GE(r.policy().nodes_size(), 2);
  const v1::PolicyNode& root = r.policy().nodes(0);
  double best = t.actions[0].expected_entropy;
  for (const ActionEntropy& a : t.actions) best = std::min(best, a.expected_entropy);
  EXPECT_NEAR(t.actions.at(static_cast<std::size_t>(root.action())).expected_entropy, best, 1e-9);
  // Every outcome leads to a frontier node: the executive replans after the push.
  for (const v1::Outcome& o : root.outcomes()) {
    bool found = false;
    for (const v1::PolicyNode& n : r.policy().nodes()) {
      if (n.id() == o.node()) {
        found = true;
        EXPECT_TRUE(n.frontier());
        EXPECT_EQ(n.action(), -1);
      }
    }
    EXPECT_TRUE(found) << o.node();
  }
  EXPECT_EQ(r.stats().expansions(), 1u);
  EXPECT_EQ(r.stats().sim_calls(), t.sim_calls);
}

TEST(StrategiesTest, IdentifyFirstPlansForACandidateOnceItIsLikelyEnough) {
  Scenario s = MakeScenario("cabinet", 1);
  s.problem.belief = {0.96, 0.01, 0.01, 0.01, 0.01};
  Recording inner;
  v1::PlanResponse r;
  ASSERT_TRUE(MakeStrategyPlanner(Strategy::kIdentifyFirst, inner, Options())->Plan(RequestOf(s.problem), &r).ok());
  EXPECT_EQ(inner.plans, 1);
  EXPECT_EQ(inner.last.problem().belief(0), 1.0);
  EXPECT_EQ(inner.last.problem().options().max_expansions(), kMaxExpansions);
}

}  // namespace
}  // namespace gkplan::study
