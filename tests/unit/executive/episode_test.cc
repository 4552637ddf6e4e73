// SPDX-License-Identifier: Apache-2.0
// Episodes of Algorithm 3 in the in-process kinematic world (the true
// mechanism of a bundled scenario, noisy camera) with the in-process planner.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "core/scenarios/scenarios.h"
#include "core/util/format.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/kinematic_world.h"

namespace gkplan::executive {
namespace {

using ::testing::HasSubstr;

constexpr double kCameraNoise = 0.002;  // [m] per coordinate
constexpr std::uint64_t kMaxExpansions = 20000;  // per plan: deterministic, no clock

EpisodeResult RunScenario(const Scenario& s, std::uint64_t seed, KinematicWorldOptions world_options = {},
                          ExecutiveOptions options = {}) {
  world_options.seed = seed;
  world_options.position_noise = kCameraNoise;
  KinematicWorld world = MakeScenarioWorld(s, world_options);
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  EpisodeResult r = Run(s.problem, world, planner, options);
  r.true_candidate = TrueCandidate(s.problem.candidates[s.truth], s.problem.vertices, s.problem.candidates);
  return r;
}

std::string Describe(const EpisodeResult& r) {
  std::string out = Format("{} ({}), {} actions, {} replans\n", r.reason, ToString(r.stop), r.actions, r.replans);
  for (const StepRecord& s : r.steps) {
    out += Format("  step {} node {} action {}: {}{}\n", s.index, s.node, s.action, s.match,
                  s.replanned ? " [replanned]" : "");
  }
  return out;
}

TEST(EpisodeTest, EveryOpenableScenarioOpensForSeedsOneToTen) {
  for (const std::string name : {"drawer", "cabinet", "latched-door", "fridge", "maybe-locked-cabinet"}) {
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      if (name == "maybe-locked-cabinet" && s.problem.candidates[s.truth].name == "locked") continue;
      const EpisodeResult r = RunScenario(s, seed);
      EXPECT_TRUE(r.success) << name << " seed " << seed << " truth " << s.problem.candidates[s.truth].name << ": "
                             << Describe(r);
      EXPECT_EQ(r.true_candidate, s.problem.candidates[s.truth].name);
    }
  }
}

}  // namespace
}  // namespace gkplan::executive
