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

/// The simulated hand holds the grasp point with a Cartesian spring and
/// applies no torque (bullet/mechanism_world.h): the handle turns freely in
/// it, so the arm only has to bring the tool frame's origin there.
reach::IkOptions PointGrip() {
  reach::IkOptions o;
  o.orientation = reach::OrientationMode::kPositionOnly;
  return o;
}

struct SimEpisode {
  EpisodeResult result;
  std::uint64_t frames = 0;
};

/// One episode with the scenario's own candidate set (over the world's
/// vertices), observed through the detector.
SimEpisode RunScenario(const Scenario& s, std::uint64_t seed, const reach::Pr2Stance& stance = reach::DefaultPr2Stance(),
                       reach::IkOptions ik = PointGrip()) {
  const WorldSpec w = WorldOf(s, seed);
  simworld::SimWorld world(w);
  SimWorldAdapter adapter(world, WorldVertexNames(w));
  reach::ArmReachability arm(ArmAt(stance), ik);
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
    reach::Pr2Stance stance = reach::DefaultPr2Stance();
    if (const char* x = std::getenv("GKPLAN_PROBE_X")) stance.X_W_footprint.translation().x() = std::atof(x);
    reach::IkOptions ik = PointGrip();
    if (std::getenv("GKPLAN_PROBE_FULL")) ik.orientation = reach::OrientationMode::kFull;
    const SimEpisode e = RunScenario(s, seed, stance, ik);
    std::printf("%s seed %d truth %s: %s frames %d\n%s", name, (int)seed, s.problem.candidates[s.truth].name.c_str(),
                e.result.true_candidate.c_str(), (int)e.frames, Describe(e.result).c_str());
  }
}

}  // namespace
}  // namespace gkplan::executive

namespace gkplan::executive {
namespace {
TEST(SimEpisodeTest, ProbeIk) {
  if (std::getenv("GKPLAN_PROBE_IK") == nullptr) GTEST_SKIP();
  // fridge seed 1's refused pose, rebuilt: rpy (pi/2, 0, 2.81016) at (0.294468, 0.183085, 1.0225)
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(2.81016, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.0, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(1.5708, Eigen::Vector3d::UnitX())).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.294468, 0.183085, 1.0225);
  for (int seeds : {64, 1000, 5000}) {
    for (auto mode : {reach::OrientationMode::kFull, reach::OrientationMode::kPositionOnly}) {
      reach::IkOptions o;
      o.random_seeds = seeds;
      o.orientation = mode;
      reach::ArmReachability arm(ArmAt(reach::DefaultPr2Stance()), o);
      std::string why;
      const bool ok = arm.Check(X, &why);
      std::printf("seeds %d mode %d: %d %s\n", seeds, (int)mode, ok, why.c_str());
    }
  }
  for (double x : {0.8, 0.85, 0.9, 0.95, 1.0}) {
    reach::Pr2Stance st = reach::DefaultPr2Stance();
    st.X_W_footprint.translation().x() = x;
    reach::ArmReachability arm(ArmAt(st));
    std::string why;
    std::printf("stance x %.2f: %d %s\n", x, arm.Check(X, &why), why.c_str());
  }
}
}  // namespace
}  // namespace gkplan::executive
