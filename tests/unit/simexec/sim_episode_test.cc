// SPDX-License-Identifier: Apache-2.0
// Episodes of Algorithm 3 on the simulated world: the Bullet truth of a
// bundled scenario's world, observed by the synthetic camera through the real
// marker detector, planned in process, every commanded hand pose checked by
// the PR2 arm's IK at the default stance.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <string>

#include "core/scenarios/scenarios.h"
#include "core/scenarios/world.h"
#include "core/util/format.h"
#include "robot_bridge/executive/executive.h"
#include "robot_bridge/executive/planner.h"
#include "robot_bridge/executive/sim_world.h"
#include "robot_bridge/reach/arm_reachability.h"
#include "robot_bridge/reach/pr2.h"

namespace gkplan::executive {
namespace {

using ::testing::HasSubstr;

constexpr std::uint64_t kMaxExpansions = 20000;  // per plan: deterministic, no clock

reach::ArmModel ArmAt(const reach::Pr2Stance& stance) {
  return reach::ArmModel::Load(GKPLAN_PR2_ARM_URDF, reach::kPr2ArmBaseLink, reach::kPr2ArmTipLink,
                               reach::CalcTorsoPose(stance));
}

/// The world of scenario `s`, its camera noise drawn from `seed`.
WorldSpec WorldOf(const Scenario& s, std::uint64_t seed) {
  WorldSpec w = MakeWorld(s);
  w.camera.noise_seed = seed;
  return w;
}

struct SimEpisode {
  EpisodeResult result;
  std::uint64_t frames = 0;
};

/// One episode with the scenario's own candidate set (over the world's
/// vertices), observed through the detector.
SimEpisode RunScenario(const Scenario& s, std::uint64_t seed, const reach::Pr2Stance& stance = reach::DefaultPr2Stance()) {
  const WorldSpec w = WorldOf(s, seed);
  simworld::SimWorld world(w);
  SimWorldAdapter adapter(world, WorldVertexNames(w));
  reach::ArmReachability arm(ArmAt(stance));
  reach::OffsetReachability hand(arm, HandInGraspFrame(adapter.options()));
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  ExecutiveOptions options;
  options.reachability = &hand;
  SimEpisode e;
  e.result = RunEpisode(s.problem, adapter, planner, options);
  e.result.true_candidate = TrueCandidate(w.truth, s.problem.vertices, s.problem.candidates);
  e.frames = adapter.frames();
  return e;
}

std::string Describe(const EpisodeResult& r) {
  std::string out = Format("{} ({}), {} actions, {} replans\n", r.reason, ToString(r.stop), r.actions, r.replans);
  for (const StepRecord& s : r.steps) {
    std::string seen;
    for (const VertexObservation& v : s.observed) seen += " " + v.id;
    out += Format("  step {} node {} action {}: {}{} [seen{}]\n", s.index, s.node, s.action, s.match,
                  s.replanned ? " [replanned]" : "", seen);
  }
  return out;
}

TEST(SimEpisodeTest, Probe) {
  const char* name = std::getenv("GKPLAN_PROBE");
  if (name == nullptr) GTEST_SKIP();
  const int seeds = std::getenv("GKPLAN_PROBE_SEEDS") ? std::atoi(std::getenv("GKPLAN_PROBE_SEEDS")) : 3;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(seeds); ++seed) {
    const Scenario s = MakeScenario(name, seed);
    const SimEpisode e = RunScenario(s, seed);
    std::printf("%s seed %d truth %s: %s frames %d\n%s", name, (int)seed, s.problem.candidates[s.truth].name.c_str(),
                e.result.true_candidate.c_str(), (int)e.frames, Describe(e.result).c_str());
  }
}

}  // namespace
}  // namespace gkplan::executive
