// SPDX-License-Identifier: Apache-2.0
// Episodes of Algorithm 3 on the simulated world: the Bullet truth of a
// bundled scenario's world, observed by the synthetic camera through the real
// marker detector, planned in process, every commanded hand pose checked by
// the PR2 arm's IK at the default stance.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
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

/// A joint of `m` in W: type, axis, a point on it (the first articulated
/// mode of every edge that has one).
struct WorldAxis {
  JointType type = JointType::kRigid;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
};

std::vector<WorldAxis> AxesOf(const Mechanism& m, const std::vector<Vertex>& vertices) {
  std::vector<WorldAxis> out;
  for (const Edge& e : m.edges) {
    for (const auto& mode : e.modes) {
      if (mode.joint.type == JointType::kRigid) continue;
      for (const Vertex& v : vertices) {
        if (v.id == e.from) out.push_back({mode.joint.type, v.pose.linear() * mode.joint.axis, v.pose * mode.joint.point});
      }
    }
  }
  return out;
}

/// The perceived candidate whose every articulated joint is the truth's
/// joint (the same type, axes within 5 degrees either way, hinge lines within
/// 2 cm; the perceived vertices and edges are not the world's, so
/// TrueCandidate's edge-by-edge test does not apply). Empty when none is.
std::string PerceivedTrueCandidate(const WorldSpec& w, const Problem& perceived) {
  const std::vector<WorldAxis> truth = AxesOf(w.truth, w.vertices);
  if (truth.empty()) return "";
  const WorldAxis& t = truth.front();
  for (const Mechanism& c : perceived.candidates) {
    const std::vector<WorldAxis> axes = AxesOf(c, perceived.vertices);
    bool all = !axes.empty();
    for (const WorldAxis& a : axes) {
      const double cosine = std::abs(a.axis.normalized().dot(t.axis.normalized()));
      all = all && a.type == t.type && cosine >= std::cos(5.0 * M_PI / 180.0) &&
            (a.type != JointType::kRevolute || (a.point - t.point).cross(t.axis.normalized()).norm() <= 0.02);
    }
    if (all) return c.name;
  }
  return "";
}

/// One episode planned with the candidates perceived from the world's first
/// frame (PerceiveProblem), observed through the detector.
SimEpisode RunPerceived(const Scenario& s, std::uint64_t seed, PerceivedProblem* perceived_out = nullptr) {
  const WorldSpec w = WorldOf(s, seed);
  simworld::SimWorld world(w);
  const PerceivedProblem perceived = PerceiveProblem(world);
  if (perceived_out != nullptr) *perceived_out = perceived;
  SimEpisode e;
  e.result.true_candidate = PerceivedTrueCandidate(w, perceived.problem);
  if (perceived.problem.candidates.empty()) {
    e.result.reason = "no candidates perceived";
    for (const std::string& why : perceived.warnings) e.result.reason += ": " + why;
    e.result.stop = StopReason::kWorldError;
    return e;
  }
  SimWorldAdapter adapter(world, perceived.observe);
  reach::ArmReachability arm(ArmAt(reach::DefaultPr2Stance()), PointGrip());
  reach::OffsetReachability hand(arm, HandInGraspFrame(adapter.options()));
  InProcessPlannerOptions planner_options;
  planner_options.max_expansions = kMaxExpansions;
  InProcessPlanner planner(planner_options);
  ExecutiveOptions options;
  options.reachability = &hand;
  const std::string truth = e.result.true_candidate;
  e.result = RunEpisode(perceived.problem, adapter, planner, options);
  e.result.true_candidate = truth;
  e.frames = adapter.frames() + 1;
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

/// Per scenario: episodes, mean actions and replans, printed for
/// docs/executive.md.
struct Tally {
  int episodes = 0, actions = 0, replans = 0, max_replans = 0;
  std::uint64_t frames = 0;
  void Add(const SimEpisode& e) {
    ++episodes;
    actions += e.result.actions;
    replans += e.result.replans;
    max_replans = std::max(max_replans, e.result.replans);
    frames += e.frames;
  }
  void Print(const std::string& what) const {
    std::printf("%s: %d episodes, %.1f actions, %.1f replans (max %d), %.1f frames per episode\n", what.c_str(), episodes,
                static_cast<double>(actions) / episodes, static_cast<double>(replans) / episodes, max_replans,
                static_cast<double>(frames) / episodes);
  }
};

// The scenario's own candidate set (latches and locks included, which
// perception cannot propose), the Bullet truth observed through the detector.
TEST(SimEpisodeTest, EveryOpenableScenarioOpensForSeedsOneToTen) {
  for (const std::string name : {"drawer", "cabinet", "latched-door", "fridge", "maybe-locked-cabinet"}) {
    std::set<std::string> truths;
    Tally tally;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      const std::string truth = s.problem.candidates[s.truth].name;
      if (name == "maybe-locked-cabinet" && truth == "locked") continue;
      truths.insert(truth);
      const SimEpisode e = RunScenario(s, seed);
      EXPECT_TRUE(e.result.success) << name << " seed " << seed << " truth " << truth << ": " << Describe(e.result);
      EXPECT_EQ(e.result.true_candidate, truth) << name << " seed " << seed;
      EXPECT_EQ(e.result.final_belief.at(s.truth).first, truth);
      // The truth is among the candidates: nothing is fitted (docs/fit.md).
      EXPECT_TRUE(e.result.fits.empty()) << name << " seed " << seed << ": " << Describe(e.result);
      tally.Add(e);
    }
    // Both hinge sides of the doors (several truths of the maybe-locked cabinet) were drawn.
    if (name != "drawer") {
      EXPECT_GE(truths.size(), 2u) << name;
    }
    tally.Print(name + " (scenario candidates)");
  }
}

// One look through the whole pipeline gives the candidates; the episode runs
// on them. The single-joint objects only: perception proposes the five axes
// of each rectangle, no latch and no lock.
TEST(SimEpisodeTest, PerceivedCandidatesOpenTheDrawerCabinetAndFridgeForSeedsOneToTen) {
  // Seeds whose first frame shows no marker that stays put: perception then
  // proposes nothing ("no axis moves the grasp vertex"), rightly. None now:
  // MakeWorld places the camera so that the grasp and a frame marker are in
  // view with every tag large enough to detect (fridge seed 7 used to be
  // blind, its frame markers all outside the image). The list stays so that a
  // blind seed is named, not just failed.
  const std::map<std::string, std::set<std::uint64_t>> kBlind = {{"drawer", {}}, {"cabinet", {}}, {"fridge", {}}};
  for (const auto& [name, blind] : kBlind) {
    Tally tally;
    std::set<std::string> truths;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      const Scenario s = MakeScenario(name, seed);
      PerceivedProblem p;
      const SimEpisode e = RunPerceived(s, seed, &p);
      if (blind.count(seed) != 0) {
        EXPECT_TRUE(p.problem.candidates.empty()) << name << " seed " << seed << " now perceives candidates";
        EXPECT_THAT(p.warnings, ::testing::Contains("no axis moves the grasp vertex: no candidates"));
        continue;
      }
      truths.insert(s.problem.candidates[s.truth].name);
      EXPECT_FALSE(e.result.true_candidate.empty())
          << name << " seed " << seed << ": the true axis is not among " << p.problem.candidates.size()
          << " perceived candidates";
      EXPECT_TRUE(e.result.success) << name << " seed " << seed << ": " << Describe(e.result);
      // The posterior ends on the candidate with the true axis.
      double best = -1.0;
      std::string believed;
      for (const auto& [candidate, probability] : e.result.final_belief) {
        if (probability > best) {
          best = probability;
          believed = candidate;
        }
      }
      EXPECT_EQ(believed, e.result.true_candidate) << name << " seed " << seed;
      // A world perception explains never triggers fitting (docs/fit.md).
      EXPECT_TRUE(e.result.fits.empty()) << name << " seed " << seed << ": " << Describe(e.result);
      tally.Add(e);
    }
    if (name != "drawer") {
      EXPECT_GE(truths.size(), 2u) << name;
    }
    tally.Print(name + " (perceived candidates)");
  }
}

TEST(SimEpisodeTest, LockedCabinetStopsWithCannotOpenAfterProbingTheAxesItsCandidatesNeverPush) {
  const Scenario s = MakeScenario("locked-cabinet", 1);
  const SimEpisode e = RunScenario(s, 1);
  EXPECT_EQ(e.result.stop, StopReason::kCannotOpen) << Describe(e.result);
  EXPECT_THAT(e.result.reason, HasSubstr("cannot open: no policy reaches the goal"));
  // The plan is infeasible at once; the probes (at most the grasp frame's
  // six axes, fewer when the arm cannot reach one) move nothing.
  EXPECT_THAT(e.result.reason, HasSubstr("along the untried axes of 'grasp''s start frame moved nothing"));
  EXPECT_THAT(e.result.reason, HasSubstr("(candidates left: locked"));
  EXPECT_GE(e.result.actions, 1);
  EXPECT_LE(e.result.actions, 6);
  EXPECT_TRUE(e.result.fits.empty());
  EXPECT_EQ(e.result.true_candidate, "locked");
}

TEST(SimEpisodeTest, MaybeLockedCabinetThatIsLockedStopsWithCannotOpenAfterTrying) {
  std::uint64_t seed = 1;
  while (MakeScenario("maybe-locked-cabinet", seed).problem.candidates[MakeScenario("maybe-locked-cabinet", seed).truth].name !=
         "locked") {
    ++seed;
  }
  const Scenario s = MakeScenario("maybe-locked-cabinet", seed);
  const SimEpisode e = RunScenario(s, seed);
  EXPECT_EQ(e.result.stop, StopReason::kCannotOpen) << Describe(e.result);
  EXPECT_THAT(e.result.reason, HasSubstr("does not move under any candidate"));
  EXPECT_THAT(e.result.reason, HasSubstr("(candidates left: locked)"));
  EXPECT_GT(e.result.actions, 0);
  EXPECT_EQ(e.result.true_candidate, "locked");
  ASSERT_FALSE(e.result.final_belief.empty());
  EXPECT_EQ(e.result.final_belief.back().first, "locked");
  EXPECT_DOUBLE_EQ(e.result.final_belief.back().second, 1.0);
}

TEST(SimEpisodeTest, AnObjectBeyondTheArmsReachStopsNamingThePose) {
  // The robot 0.4 m farther back than the default stance: the cabinet's
  // handle (about 1.06 m from the shoulder) is out of the arm's 1.001 m.
  const Scenario s = MakeScenario("cabinet", 1);
  reach::Pr2Stance back = reach::DefaultPr2Stance();
  back.X_W_footprint.translation().x() += 0.4;
  const SimEpisode e = RunScenario(s, 1, back);
  EXPECT_EQ(e.result.stop, StopReason::kUnreachable) << Describe(e.result);
  EXPECT_THAT(e.result.reason, ::testing::ContainsRegex(
                                   R"(^unreachable: step 0 commands the hand to \([-0-9.]+, [-0-9.]+, [-0-9.]+\) in W)"));
  EXPECT_THAT(e.result.reason, HasSubstr("from r_shoulder_pan_joint at p_W = (1.2, 0.188, 0.990675) m; the arm reaches "
                                         "at most 1.001 m"));
  EXPECT_EQ(e.result.actions, 0);
}

TEST(SimEpisodeTest, ARigidGripCannotFollowTheFridgeDoorFromTheDefaultStance) {
  // With the hand's orientation held (IkOptions kFull: the fingers locked on
  // the bar, turning with the door), the door swings the handle toward the
  // robot and the elbow runs out of flex before the 0.4 m goal; the point
  // grip of the simulated hand opens it (the test above).
  const Scenario s = MakeScenario("fridge", 1);
  reach::IkOptions rigid;
  rigid.orientation = reach::OrientationMode::kFull;
  const SimEpisode e = RunScenario(s, 1, reach::DefaultPr2Stance(), rigid);
  EXPECT_EQ(e.result.stop, StopReason::kUnreachable) << Describe(e.result);
  EXPECT_THAT(e.result.reason, HasSubstr("r_elbow_flex_joint"));
  EXPECT_GE(e.result.actions, 3);  // it did open part of the way
}

TEST(SimEpisodeTest, TheSameSeedGivesTheSameEpisode) {
  for (const std::string name : {"cabinet", "latched-door"}) {
    const Scenario s = MakeScenario(name, 3);
    const EpisodeResult a = RunScenario(s, 3).result;
    const EpisodeResult b = RunScenario(s, 3).result;
    EXPECT_EQ(a.reason, b.reason);
    ASSERT_EQ(a.steps.size(), b.steps.size()) << name;
    ASSERT_GT(a.steps.size(), 0u);
    for (std::size_t k = 0; k < a.steps.size(); ++k) {
      EXPECT_EQ(a.steps[k].action, b.steps[k].action) << name << " step " << k;
      EXPECT_EQ(a.steps[k].match, b.steps[k].match) << name << " step " << k;
      EXPECT_TRUE(a.steps[k].X_W_hand.isApprox(b.steps[k].X_W_hand, 0.0)) << name << " step " << k;
      ASSERT_EQ(a.steps[k].observed.size(), b.steps[k].observed.size());
      for (std::size_t v = 0; v < a.steps[k].observed.size(); ++v) {
        EXPECT_EQ(a.steps[k].observed[v].id, b.steps[k].observed[v].id);
        EXPECT_EQ(a.steps[k].observed[v].X_WV.matrix(), b.steps[k].observed[v].X_WV.matrix());
      }
      EXPECT_EQ(a.steps[k].belief, b.steps[k].belief);
    }
    ASSERT_EQ(a.plans.size(), b.plans.size());
    for (std::size_t k = 0; k < a.plans.size(); ++k) EXPECT_EQ(a.plans[k].expansions, b.plans[k].expansions);
  }
  // Another camera noise seed gives other sightings.
  const Scenario s = MakeScenario("cabinet", 3);
  const WorldSpec w3 = WorldOf(s, 3), w4 = WorldOf(s, 4);
  simworld::SimWorld world3(w3), world4(w4);
  SimWorldAdapter a3(world3, WorldVertexNames(w3)), a4(world4, WorldVertexNames(w4));
  const WorldObservation z3 = a3.Observe(), z4 = a4.Observe();
  ASSERT_EQ(z3.vertices.size(), z4.vertices.size());
  bool differ = false;
  for (std::size_t v = 0; v < z3.vertices.size(); ++v) {
    differ = differ || (z3.vertices[v].visible && !z3.vertices[v].X_WV.isApprox(z4.vertices[v].X_WV, 0.0));
  }
  EXPECT_TRUE(differ);
}

}  // namespace
}  // namespace gkplan::executive
